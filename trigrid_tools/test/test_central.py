import math

import pytest
from test_omniscient import line

from trigrid_agent.grid import NEIGHBOUR_OFFSETS, Grid, neighbours
from trigrid_tools.central import search_steps, sensed_sets
from trigrid_tools.omniscient import edge_masks
from trigrid_world import engine
from trigrid_world.params import RunParams


def six(masks: dict):
    """Sensing of a robot that sees its six neighbours (rs of one side)."""
    return lambda v: {v, *(w for w in neighbours(v) if w in masks)}


def test_robots_go_to_distinct_frontier_vertices():
    ten = line(0, 9)
    assert search_steps(ten, [(0, 0)], six(ten)) == 9
    assert search_steps(ten, [(0, 0), (9, 0)], six(ten)) == 4
    # two robots on one vertex split up: one each way, not both to the nearer vertex
    nine = line(0, 8)
    assert search_steps(nine, [(4, 0), (4, 0)], six(nine)) == 4


def tree(edges: list[tuple[tuple[int, int], tuple[int, int]]]) -> dict:
    """The masks of a graph of lattice vertices joined only by `edges`."""
    joined = {frozenset(e) for e in edges}
    vertices = {v for e in edges for v in e}
    return {u: 1 + sum(1 << i for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS)
                       if frozenset((u, (u[0] + da, u[1] + db))) not in joined)
            for u in vertices}


def test_a_robot_with_nothing_of_its_own_follows_to_where_the_work_will_be():
    # a stem (0,0)-(3,0) that forks into (4,0)-(6,0) and (3,1)-(3,3); both robots start at
    # the stem's end. The second trails the first (no frontier vertex of its own) and so
    # stands at the fork when it opens: 3 steps up the stem, 3 along each arm.
    stem = [((a, 0), (a + 1, 0)) for a in range(3)]
    arms = [((a, 0), (a + 1, 0)) for a in range(3, 6)] + [((3, b), (3, b + 1)) for b in range(3)]
    fork = tree(stem + arms)
    assert search_steps(fork, [(0, 0), (0, 0)], six(fork)) == 6


def test_what_no_robot_sensed_is_not_planned_for():
    blind = line(0, 4)
    assert search_steps(blind, [(0, 0)], lambda v: {v}, limit=50) is None
    with pytest.raises(ValueError, match="vertex of T"):
        search_steps(blind, [(7, 0)], six(blind))


def test_on_a_map_it_is_never_below_the_lower_bound_and_the_same_every_time():
    for robots, seed in ((1, 0), (4, 1), (12, 2)):
        world, _ = engine.through_stage1(RunParams(map="corridors", robots=robots, seed=seed))
        masks = edge_masks(world.wmap, world.reference, world.vertices)
        sensed = sensed_sets(world.reference, world.vertices, world.sensing_reach)
        v = next(iter(world.vertices))
        assert v in sensed(v) and all(w in sensed(v) for w in neighbours(v)
                                      if w in world.vertices)
        steps = search_steps(masks, world.search_starts, sensed)
        assert steps == search_steps(masks, world.search_starts, sensed)
        assert world.lower_bound <= steps < 2 * len(masks)


def test_sensing_holds_every_vertex_within_reach_however_long_the_reach():
    ref = Grid(0.4, 0.3, -0.2, 1.0)
    box = {(a, b) for a in range(-30, 31) for b in range(-30, 31)}
    for reach in (1.0, 2.5, 10.0, 17.3, 25.0):
        sensed = sensed_sets(ref, box, reach)
        p = ref.vertex((0, 0))
        want = {w for w in box if math.dist(ref.vertex(w), p) <= reach + 1e-9}
        assert sensed((0, 0)) == want


import pytest

from trigrid_agent.consensus import Agreement, average, within
from trigrid_agent.grid import Grid, heading_difference
from trigrid_world import engine
from trigrid_world.params import RunParams


def test_average_is_eq_1():
    own = Grid(0.1, 0.0, 0.0, 1.0)
    others = [Grid(0.2, 3.0, 0.0, 1.0), Grid(0.3, 0.0, 3.0, 1.0)]
    g = average(own, others)
    assert g.q == pytest.approx((1.0, 1.0))
    assert heading_difference(g.theta, 0.2) < 1e-3


def test_agreement_needs_consecutive_settled_steps_and_a_neighbour():
    g = Grid(0.1, 0.0, 0.0, 1.0)
    a = Agreement(tolerance=1e-6, agree_steps=3)
    assert not a.update(g, g, [g], 0.0)
    assert not a.update(g, g, [g], 0.0)
    assert not a.update(g, g, [Grid(0.2, 0.0, 0.0, 1.0)], 0.0)  # a neighbour disagrees
    assert a.settled == 0
    assert not a.update(g, g, [], 0.0)  # heard nobody
    for _ in range(2):
        assert not a.update(g, g, [g], 0.0)
    assert a.update(g, g, [g], 0.0)
    alone = Agreement(1e-6, 1, need_neighbours=False)
    assert alone.update(g, g, [], 0.0)
    assert not Agreement(1e-6, 1).update(g, g, [g], 0.5)  # it moved
    assert within(g, Grid(0.1 + 1e-7, 1e-7, 0.0, 1.0), 1e-6)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("robots", [2, 5, 12])
def test_theorem_3_1_consensus_on_one_grid_from_private_frames(seed, robots):
    """Random starts (connected at k=0), random private frames and headings: one grid."""
    params = RunParams(map="paper_like", robots=robots, seed=seed, max_steps=400)
    world, bots = engine.build(params)
    while not world.done and world.consensus_steps is None:
        world.advance({i: bots[i].step(world.observation(i), world.inbox(i))
                       for i in sorted(world.live)})
    assert world.consensus_steps is not None, "stage 1 never agreed"
    ref = world.reference
    for i in world.robot_ids:
        g = world._world_grid(i)
        assert heading_difference(g.theta, ref.theta) < 1e-4
        assert ref.offset_from_vertex(g.q) < 1e-4
    assert world.grid_spread() < 1e-4
    # a robot whose last stage-1 step was refused stands off the grid; its first stage-2 step
    # puts it on a vertex of the common grid, and then every robot stands on one (eq. 2)
    off = [i for i in world.robot_ids if ref.offset_from_vertex(world.positions[i]) >= 1e-2]
    assert all(not world.moved[i] for i in off)
    world.advance({i: bots[i].step(world.observation(i), world.inbox(i))
                   for i in sorted(world.live)})
    for i in world.robot_ids:
        assert ref.offset_from_vertex(world.positions[i]) < 1e-2

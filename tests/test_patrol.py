"""Patrol mode (issue 10, part 1): eq. (4) without the stop rule, for a window after T^ was
first covered, and the idleness metrics recomputed here from the run's own positions."""

from __future__ import annotations

import json
import math
import subprocess
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import TRIGRID, direct_and_ros
from trigrid_agent import policy
from trigrid_agent.grid import NEIGHBOUR_OFFSETS, Grid
from trigrid_agent.messages import SEARCH, VISITED
from trigrid_agent.policy import View
from trigrid_agent.policy.cycle import tour
from trigrid_agent.robot_map import RobotMap
from trigrid_world import engine
from trigrid_world.mapfile import MapError
from trigrid_world.params import RunParams


def recompute(params: RunParams) -> tuple[dict, dict]:
    """(summary, idleness from the positions of every step, by this test's own reckoning)."""
    last: dict = {}
    per_step: list[tuple[float, int]] = []
    covered_at: list[int] = []

    pending: list[tuple[int, tuple[float, float]]] = []

    def on_step(world, _exchange) -> None:
        # a robot in stage 2 visits where it stands; visits before the team agreed count
        # once the common grid is known
        pending.extend((world.k, world.positions[i]) for i in sorted(world.live)
                       if world.stages[i] == SEARCH)
        ref = world.reference
        if ref is None:
            return
        for k, p in pending:
            lb = ref.label(p)
            if lb in world.vertices and math.dist(ref.vertex(lb), p) <= 1e-2 * world.wmap.side:
                last[lb] = k
        pending.clear()
        if covered_at:
            idle = [world.k - last[v] for v in world.vertices]
            per_step.append((sum(idle) / len(idle), max(idle)))
        elif len(last) == len(world.vertices):
            covered_at.append(world.k)

    world = engine.run(params, on_step)
    s = world.summary()
    n = len(world.vertices) / params.robots
    avg = sum(a for a, _ in per_step) / len(per_step)
    worst = max(w for _, w in per_step)
    return s, {"idleness_average": avg, "idleness_worst": worst,
               "idleness_average_norm": avg / n, "idleness_worst_norm": worst / n,
               "patrol_steps": len(per_step), "covered_at": covered_at[0]}


@pytest.mark.parametrize("policy", ["paper", "split"])
def test_patrol_runs_the_window_and_its_idleness_is_what_the_positions_say(policy):
    params = RunParams(map="corridors", robots=5, seed=2, policy=policy, mode="patrol",
                       patrol_steps=150)
    s, mine = recompute(params)
    assert s["complete"] and s["mode"] == "patrol"
    assert s["steps"] == mine["covered_at"] + 150 == s["consensus_steps"] + s["search_steps"] + 150
    assert s["patrol_steps"] == mine["patrol_steps"] == 150
    for key in ("idleness_average", "idleness_average_norm", "idleness_worst_norm"):
        assert s[key] == pytest.approx(mine[key], rel=1e-5), key
    assert s["idleness_worst"] == mine["idleness_worst"]
    assert "patrol window of 150 steps" in s["end_reason"]


def test_the_default_window_is_20_times_the_vertices_per_robot():
    s = engine.run(RunParams(map="corridors", robots=6, seed=1, mode="patrol")).summary()
    assert s["patrol_steps"] == 20 * math.ceil(s["vertices"] / 6)


def test_search_mode_is_unchanged_and_has_no_idleness():
    s = engine.run(RunParams(map="corridors", robots=3, seed=0)).summary()
    assert s["mode"] == "search" and "idleness_average" not in s
    assert s["end_reason"] == "complete"


def test_a_ros_patrol_run_gives_the_direct_run(tmp_path):
    out = direct_and_ros(tmp_path, ["--map", "corridors", "--robots", "3", "--seed", "4",
                                    "--mode", "patrol", "--patrol-steps", "40"])
    keys = ("steps", "search_steps", "idleness_average", "idleness_worst", "path_lengths")
    assert {k: out["ros"][k] for k in keys} == {k: out["direct"][k] for k in keys}


@pytest.mark.parametrize("args", [["--patrol-steps", "0"], ["--patrol-steps", "-5"],
                                  ["--mode", "bogus"]])
def test_bad_patrol_input_is_one_line_exit_2(tmp_path, args):
    out = tmp_path / "o"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--mode", "patrol", *args,
                        "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "trigrid:" in r.stderr
    assert not out.exists()


# ----------------------------------------------------------- patrol policies (part 2)
def positions(params: RunParams) -> list:
    trace: list = []
    engine.run(params, lambda w, _e: trace.append(dict(w.positions)))
    return trace


def test_random_is_eq_4_without_eq_5_the_moves_paper_makes_in_a_patrol():
    base = RunParams(map="corridors", robots=4, seed=6, mode="patrol", patrol_steps=60)
    assert positions(replace(base, policy="random")) == positions(replace(base, policy="paper"))


@pytest.mark.parametrize("name", ["random", "conscientious", "cycle"])
def test_patrol_policies_refuse_a_search(name):
    with pytest.raises(MapError, match="patrol"):
        RunParams(policy=name)
    RunParams(policy=name, mode="patrol")  # and are fine in a patrol


def grid_map(cols: int, rows: int) -> RobotMap:
    m = RobotMap()
    for a in range(cols):
        for b in range(rows):
            m.mark((a, b), VISITED)
    return m


def test_conscientious_goes_where_the_last_visit_is_oldest():
    m = grid_map(5, 5)
    here = (2, 2)
    cands = tuple(sorted((here[0] + da, here[1] + db) for da, db in NEIGHBOUR_OFFSETS))
    visits = {c: 10 + i for i, c in enumerate(cands)}
    oldest = cands[0]
    for seed in range(10):
        p = policy.make("conscientious", np.random.default_rng(seed), 1)
        v = View(here, cands, m, Grid(0.0, 0.0, 0.0, 1.0), visits=visits)
        assert p.choose(v) == oldest
    # a neighbour never visited (0) is the oldest of all; ties are drawn among the oldest
    visits2 = dict(visits) | {cands[3]: 0, cands[5]: 0}
    picks = {policy.make("conscientious", np.random.default_rng(s), 1).choose(
        View(here, cands, m, Grid(0.0, 0.0, 0.0, 1.0), visits=visits2)) for s in range(40)}
    assert picks == {cands[3], cands[5]}


def test_conscientious_robots_learn_each_others_visits_over_the_radio():
    world, robots = engine.build(RunParams(map="corridors", robots=3, seed=1, mode="patrol",
                                           policy="conscientious", patrol_steps=30))
    stood: dict[int, dict] = {i: {} for i in robots}   # robot -> label -> its own last visit

    def on_step(_w, exchange) -> None:
        for i, o in exchange.observations.items():
            if robots[i].grid is not None:
                stood[i][robots[i].grid.label((o.x, o.y))] = o.step

    engine.drive(world, robots, on_step)
    for i, r in robots.items():
        # a last visit newer than the robot's own there can only have come over the radio
        heard = [v for v, k in r.visits.states.items() if k > stood[i].get(v, 0)]
        assert len(heard) >= 5, f"robot {i} heard of {len(heard)} visits only"

def free_edge(masks: dict, u, w) -> bool:
    i = NEIGHBOUR_OFFSETS.index((w[0] - u[0], w[1] - u[1]))
    return not (masks[u] - 1) >> i & 1 and not (masks[w] - 1) >> ((i + 3) % 6) & 1


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 9), st.integers(1, 9), st.sets(st.tuples(st.integers(0, 8),
                                                               st.integers(0, 8)), max_size=12))
def test_the_tour_is_a_closed_walk_through_every_vertex_along_free_edges(cols, rows, walls):
    """Blocked edges cut some grid edges; the walk must use only free ones and close."""
    cells = {(a, b) for a in range(cols) for b in range(rows)}
    masks = {v: 1 for v in cells}
    for a, b in walls:  # block the edge from (a, b) in direction 0 both ways, if both exist
        u, w = (a, b), (a + 1, b)
        if u in cells and w in cells:
            masks[u] = ((masks[u] - 1) | 1) + 1
            masks[w] = ((masks[w] - 1) | 1 << 3) + 1
    # only connected instances: the tour is defined on T^, which is connected by definition
    seen, todo = {min(cells)}, [min(cells)]
    while todo:
        u = todo.pop()
        for da, db in NEIGHBOUR_OFFSETS:
            w = (u[0] + da, u[1] + db)
            if w in cells and w not in seen and free_edge(masks, u, w):
                seen.add(w)
                todo.append(w)
    if seen != cells:
        return
    walk = tour(frozenset(masks.items()))
    assert set(walk) == cells
    for u, w in zip(walk, walk[1:] + walk[:1], strict=True):
        if len(walk) > 1:
            assert w != u and free_edge(masks, u, w), (u, w)
    assert tour(frozenset(masks.items())) == walk   # a function of the set alone


def test_the_tour_is_the_shortest_walk_of_its_starts():
    """A comb (a spine with dead-end teeth, no free edge between teeth): the walk from the
    lowest label walks back out of one tooth more than the walk the tour keeps."""
    from trigrid_agent.policy.cycle import _walk_from

    cells = {(a, 0) for a in range(7)} | {(2 * t, b) for t in range(4) for b in range(1, 4)}
    masks = {}
    for u in cells:
        blocked = sum(1 << i for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS)
                      if (u[0] + da, u[1] + db) not in cells
                      or (u[1] > 0 and u[1] + db > 0 and da != 0))   # teeth apart
        masks[u] = 1 + blocked
    walk = tour(frozenset(masks.items()))
    assert set(walk) == cells
    assert len(walk) < len(_walk_from(masks, min(masks)))


def test_the_tour_of_an_open_grid_is_short():
    cells = {(a, b): 1 for a in range(12) for b in range(10)}
    walk = tour(frozenset(cells.items()))
    assert len(walk) <= 1.15 * len(cells)


def test_cycle_robots_end_up_evenly_spaced_on_one_walk():
    """After joining, every vertex is visited at least every ceil(L/n) + 1 steps, where L is
    the walk every robot computed (the same one in each), plus how far the robot that joined
    latest trails its slot."""
    params = RunParams(map="corridors", robots=4, seed=2, policy="cycle", mode="patrol",
                       patrol_steps=400)
    world, robots = engine.build(params)
    last: dict = {}
    gaps: list[int] = []
    tail_from: list[int] = []

    def on_step(w, _e) -> None:
        ref = w.reference
        if ref is None or w.complete_step is None:
            return
        if not tail_from:
            tail_from.append(w.k + 200)   # joining takes less than 200 steps here
        for i in w.live:
            lb = ref.label(w.positions[i])
            if lb in w.vertices:
                if lb in last and w.k > tail_from[0]:
                    gaps.append(w.k - last[lb])
                last[lb] = w.k
        if w.k > tail_from[0]:
            gaps.extend(w.k - last.get(v, 0) for v in w.vertices)

    engine.drive(world, robots, on_step)
    walks = {r.policy.walk for r in robots.values()}
    assert len(walks) == 1, "every robot must compute the same walk"
    (walk,) = walks
    assert len(walk) >= len(world.vertices)
    trail = [(r.policy.slot(world.k) - r.policy.at) % len(walk) for r in robots.values()]
    late = max([t for t in trail if t < len(walk) // 2] + [0])
    assert late < len(walk) // 8
    assert max(gaps) <= -(-len(walk) // 4) + 1 + late


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 5), st.integers(-4, 4), st.integers(-4, 4), st.floats(0, 6.28))
def test_edge_masks_survive_adopting_the_same_lattice_in_another_basis(k, a, b, theta):
    """A robot that adopts a grid of the same lattice (theta + k 60 degrees, q moved by a
    lattice vector) keeps its edge masks: each blocked edge is the same pair of points."""
    from trigrid_agent.grid import label_map

    old = Grid(theta, 0.3, -1.2, 1.0)
    qx, qy = old.vertex((a, b))
    new = Grid(theta + k * math.pi / 3, qx, qy, 1.0)
    relabel = label_map(old, new, 1e-9)
    assert relabel is not None
    turn = relabel.turn
    u = (2, -1)
    for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS):
        w_old = old.vertex((u[0] + da, u[1] + db))
        nu = new.label(old.vertex(u))
        assert relabel(u) == nu
        dj = NEIGHBOUR_OFFSETS[turn[i]]
        w_new = new.vertex((nu[0] + dj[0], nu[1] + dj[1]))
        assert math.dist(w_old, w_new) < 1e-9
    assert sorted(turn) == list(range(6))


def test_the_bag_alone_gives_the_summarys_idleness_and_the_picture(tmp_path):
    """An independent reader needs nothing but the bag: positions, stages and the map."""
    from trigrid_tools import cli
    from trigrid_tools.bagfile import read

    out = tmp_path / "run"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--map", "corridors",
                        "--robots", "4", "--seed", "3", "--mode", "patrol", "--policy", "cycle",
                        "--patrol-steps", "90", "--out", str(out), "--quiet", "--no-plot"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    run = read(out / "bag")
    assert run.mode == "patrol"
    idle = run.idleness(run.world_map())
    assert idle is not None and len(idle.steps) == s["patrol_steps"] == 90
    assert sum(idle.average) / len(idle.average) == pytest.approx(s["idleness_average"])
    assert max(idle.worst) == s["idleness_worst"]
    assert len(idle.labels) == s["vertices"]
    assert cli.main(["inspect", str(out / "bag"), "--plot", str(tmp_path / "p")]) == 0
    assert (tmp_path / "p" / "idleness.png").stat().st_size > 10_000


def _on_a_ring(here: int, visits: dict[int, int], step: int = 100, ring: int = 40):
    """Robot 1 of 2 on a walk that is a ring of `ring` vertices joined in walk order, standing
    on walk position `here` at `step`, knowing the last visits `visits` (walk position: step)."""
    walk = tuple((i, 0) for i in range(ring))
    pol = policy.make("cycle", np.random.default_rng(0), 1, 2)
    pol.walk = walk
    pol.steps = lambda u: [((u[0] + 1) % ring, 0), ((u[0] - 1) % ring, 0)]
    view = View(walk[here], (), RobotMap(), Grid(0.0, 0.0, 0.0, 1.0), step=step,
                visits={walk[x]: k for x, k in visits.items()})
    return pol, view


def test_cycle_joins_where_its_first_lap_waits_least():
    """Its first lap is the 20 walk positions from its slot's (0); the robot stands on 4."""
    # the positions it would skip were visited a moment ago, those ahead long ago: it joins
    # on time at 2 (the two it skips can wait for the robot behind)
    pol, view = _on_a_ring(4, {x: 99 for x in range(4)})
    assert pol._meeting(view, 0) == 2
    # the other way round: it goes back to its slot's position, 4 steps late, skipping none
    pol, view = _on_a_ring(4, {x: 99 for x in range(4, 40)})
    assert pol._meeting(view, 0) == 0
    # standing on its slot's position: it stays, whatever it knows
    pol, view = _on_a_ring(7, {})
    assert pol._meeting(view, 7) == 7


def test_cycle_shares_last_visits_until_it_has_joined():
    pol, _ = _on_a_ring(0, {})
    pol.at = None
    assert pol.uses_visits
    pol.at = 3
    assert not pol.uses_visits


def test_cycle_robots_reach_their_meeting_point_as_planned():
    """A robot heads for a walk position near its slot and gets there in the time it planned
    for: distances go along edges known to be free. (The robot's own map takes unseen edges
    for free; on a map with walls thinner than a side that made robots aim for positions they
    reached far too late.)"""
    from trigrid_agent.policy import cycle

    params = RunParams(map="office", robots=12, seed=2, policy="cycle", mode="patrol",
                       patrol_steps=100)
    world, robots = engine.build(params)
    planned: dict[int, tuple[int, int]] = {}   # robot -> (step it chose, free distance)
    took: dict[int, int] = {}
    for i, r in robots.items():
        pol = r.policy
        plain = pol.choose

        def watched(view, pol=pol, plain=plain, i=i):
            if i in planned and i not in took and view.here == pol.walk[pol.at]:
                took[i] = view.step - planned[i][0]
            fresh = pol.at is None
            out = plain(view)
            if fresh and pol.at is not None and i not in planned:
                planned[i] = (view.step, cycle.distances(pol.steps, view.here)[pol.walk[pol.at]])
            return out
        pol.choose = watched
    engine.drive(world, robots)
    assert sorted(took) == sorted(robots)
    assert took == {i: planned[i][1] for i in took}

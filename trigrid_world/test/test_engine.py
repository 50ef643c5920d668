"""The direct engine: complete searches (Theorem 3.2), exact repeatability."""

import gc
import weakref

import pytest

from trigrid_world import engine
from trigrid_world.params import RunParams


@pytest.mark.parametrize("map_name", ["paper_like", "corridors"])
@pytest.mark.parametrize("robots,seed", [(1, 0), (3, 0), (3, 1), (7, 2), (12, 3)])
def test_theorem_3_2_every_vertex_is_visited(map_name, robots, seed):
    w = engine.run(RunParams(map=map_name, robots=robots, seed=seed))
    s = w.summary()
    assert s["complete"], s["end_reason"]
    assert w.visited == w.vertices and len(w.vertices) > 100
    assert sum(s["first_visits"]) == s["vertices"]
    assert s["search_steps"] > 0 and s["consensus_steps"] > 0


def test_same_seed_same_run_different_seed_different_run():
    a = engine.run(RunParams(robots=4, seed=11))
    b = engine.run(RunParams(robots=4, seed=11))
    c = engine.run(RunParams(robots=4, seed=12))
    assert a.trajectory == b.trajectory
    assert a.summary() == b.summary()
    assert a.trajectory != c.trajectory


def test_shared_frames_debug_option_also_completes():
    s = engine.run(RunParams(robots=3, seed=0, frames="shared")).summary()
    assert s["complete"]


def test_the_stop_rule_ends_a_search_without_the_world():
    """Robots stop by eq. (5) on their own maps: after completion all of them agree to stop."""
    world, robots = engine.build(RunParams(map="corridors", robots=3, seed=4))
    while not world.done:
        world.advance({i: robots[i].step(world.observation(i), world.inbox(i))
                       for i in sorted(world.live)})
    assert world.end_reason == "complete"
    # keep stepping past completion: the robots learn from each other that nothing is left
    world.done = False
    for _ in range(20000):
        replies = {i: robots[i].step(world.observation(i), world.inbox(i)) for i in world.live}
        world.done = False
        world.advance(replies)
        if all(r.status.stopped for r in replies.values()):
            break
    assert all(r.status.stopped for r in replies.values())


@pytest.mark.parametrize("params", [
    RunParams(map="corridors", robots=8, seed=2, policy="paper"),  # grids adopted in stage 2
    RunParams(map="corridors", robots=6, seed=2, policy="split", message_loss=0.3),
    RunParams(map="paper_like", robots=5, seed=3, policy="cycle", mode="patrol",
              patrol_steps=200),
    RunParams(map="office", robots=6, seed=4, policy="split", targets=3),
], ids=["paper", "split-loss", "cycle-patrol", "targets"])
def test_a_robot_that_remembers_a_sensing_moves_as_one_that_takes_it_in_afresh(
        params, monkeypatch):
    """The direct engine names each sensing (Observation.sensed_key), and a robot back where
    it sensed the same reuses its candidates instead of marking the sensing again; over ROS
    there is no key. Both must give the same run, step by step."""
    from dataclasses import replace

    from trigrid_agent.robot import Robot
    from trigrid_world.world import World

    afresh = {"keyed": 0, "unkeyed": 0}
    take_in, observe = Robot._sensed_labels, World.observation

    def counted(self, sensed, grid):
        afresh[run] += 1
        return take_in(self, sensed, grid)

    monkeypatch.setattr(Robot, "_sensed_labels", counted)
    trajectories = {}
    for run in afresh:
        if run == "unkeyed":
            monkeypatch.setattr(World, "observation",
                                lambda self, i: replace(observe(self, i), sensed_key=None))
        world = engine.run(params)
        trajectories[run] = (world.trajectory, world.summary())
    assert trajectories["keyed"] == trajectories["unkeyed"]
    assert afresh["keyed"] < afresh["unkeyed"], afresh  # the memo was used


@pytest.mark.parametrize("params", [
    RunParams(map="paper_like", robots=5, seed=2, policy=p) for p in
    ("paper", "nearest", "spread", "split")
] + [
    RunParams(map="corridors", robots=6, seed=1, policy=p, mode="patrol", patrol_steps=150)
    for p in ("random", "conscientious", "cycle")
] + [
    RunParams(map="office", robots=4, seed=3, policy="split", targets=3),
    RunParams(map="paper_like", robots=6, seed=5, policy="split", message_loss=0.3,
              comm_delay=2, frames="shared"),
], ids=lambda p: f"{p.policy}-{p.mode}-{p.targets}-{p.message_loss}")
def test_a_run_makes_no_reference_cycles(params):
    """What lets drive() pause the cyclic collector: everything a step drops is freed by
    reference counting, so the collector, run at the end, finds nothing left behind."""
    world, robots = engine.build(params)
    gc.collect()
    with engine.collector_paused():
        engine.drive(world, robots)
        left = gc.collect()
    assert world.done and world.k > 50
    assert left == 0, f"{left} objects in reference cycles"


def test_a_recorded_run_makes_no_reference_cycles(tmp_path, monkeypatch):
    """`trigrid run`'s direct engine pauses the collector around the bag's writes too."""
    from contextlib import contextmanager

    from trigrid_world.progress import ProgressLine
    from trigrid_world.runners import run_direct

    left, paused = [], engine.collector_paused

    @contextmanager
    def checked():
        gc.collect()             # what came before the steps is not theirs
        with paused():
            yield
            left.append(gc.collect())

    monkeypatch.setattr(engine, "collector_paused", checked)
    summary = run_direct(RunParams(map="paper_like", robots=4, seed=3, policy="split"),
                         tmp_path / "run", ProgressLine(quiet=True))
    assert summary["complete"] and (tmp_path / "run" / "bag").exists()
    assert left == [0]


def test_what_a_run_keeps_is_not_scanned_again_after_the_pause():
    """The pause ends by moving what the run kept to the oldest generation: the young one is
    empty, so the allocations right after a run start no collection (which would scan the
    whole world, as young, to find nothing)."""
    world, robots = engine.build(RunParams(map="paper_like", robots=5, seed=2, policy="split"))
    starts: list[int] = []

    def note(phase: str, info: dict) -> None:
        if phase == "start":
            starts.append(info["generation"])

    gc.callbacks.append(note)
    try:
        with engine.collector_paused():
            engine.drive(world, robots)
        young = gc.get_count()[0]
        after = [[] for _ in range(100)]   # well under the young generation's threshold
    finally:
        gc.callbacks.remove(note)
    assert world.done and len(after) == 100
    assert young < 10, young
    assert starts == [], starts


def test_garbage_cycles_from_before_the_pause_are_still_collected():
    class Node:
        pass

    node = Node()
    node.me = node                  # a cycle that only the collector frees
    gone = weakref.ref(node)
    del node
    with engine.collector_paused():
        pass
    assert gc.get_freeze_count() == 0   # nothing is left frozen
    gc.collect()
    assert gone() is None


def test_the_collector_is_restored_as_it_was():
    assert gc.isenabled()
    with pytest.raises(RuntimeError), engine.collector_paused():
        assert not gc.isenabled()
        raise RuntimeError
    assert gc.isenabled()
    gc.disable()
    try:
        with engine.collector_paused():
            pass
        assert not gc.isenabled()   # a caller that paused it keeps it paused
    finally:
        gc.enable()


@pytest.mark.parametrize("seed,lost,back", [(188, 38, 127), (618, 55, 116)])
def test_a_robot_restarted_with_no_state_ends_on_the_teams_grid(seed, lost, back):
    """Robot 1, whose grid the team took, is lost and restarted with no state (as a ROS robot
    process is). Alone at first, it freezes a grid of its own under its own id; the step in
    the origin tells that grid from the team's, and the earlier wins, so it takes the team's
    grid when they meet, and the search completes. With the id alone as the origin, the
    team read the new grid's map fragments with the old grid's labels and stopped with
    vertices of T^ unvisited (3 and 7 of them)."""
    from trigrid_agent.robot import Robot, origin_of

    p = RunParams(map="paper_like", robots=3, seed=seed, policy="paper")
    world, robots = engine.build(p)
    origins = []
    while not world.done:
        engine.step(world, robots)
        if world.k == lost:
            team = robots[2].origin
            world.mark_lost(1)
        if world.k == back:
            robots[1] = Robot(1, p.robot_params(world.wmap), p.seed)
            world.rejoin(1)
        if world.k > back and robots[1].origin not in origins[-1:]:
            origins.append(robots[1].origin)
    s = world.summary()
    assert s["complete"], s["end_reason"]
    assert team == robots[2].origin and team >> 20 == 1     # robot 1 froze the team's grid
    own = origins[1]
    assert origins == [0, own, team] and own > team and own >> 20 == 1
    assert own == origin_of(1, own & 0xFFFFF) and (own & 0xFFFFF) > back


def test_an_unlimited_radio_keeps_the_starts_and_reaches_every_robot():
    """The benches' yardstick: the team placed as the map's rc places it, then heard by every
    robot from anywhere; with the map's radio the same robots hear only some of the team."""
    params = RunParams(map="office", robots=12, seed=2, policy="split")
    plain, _ = engine.build(params)
    world, robots = engine.build(params, unlimited_radio=True)
    assert world.positions == plain.positions and world.wmap.comm_range > 60
    heard = [len(o.neighbours) for o in engine.step(world, robots).observations.values()]
    assert heard == [11] * 12
    assert min(len(plain.neighbours_of(i)) for i in plain.robot_ids) < 11
    s = engine.drive(world, robots).summary()
    assert s["complete"] and s["search_steps"] < engine.run(params).summary()["search_steps"]

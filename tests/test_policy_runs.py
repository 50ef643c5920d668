"""The stage-2 policies in whole runs: the paper policy pinned to the runs it gave before the
other policies existed, each other policy faster, declared targets through two frames."""

import numpy as np
import pytest

from trigrid_agent import policy
from trigrid_world import engine
from trigrid_world.params import RunParams


@pytest.mark.parametrize("robots,seed,steps", [(3, 0, 350), (12, 0, 134), (12, 1, 208),
                                               (12, 2, 223)])
def test_paper_policy_runs_are_unchanged(robots, seed, steps):
    """Pinned from the runs before the other policies existed (same seed, same run)."""
    s = engine.run(RunParams(robots=robots, seed=seed, policy="paper")).summary()
    assert s["search_steps"] == steps


@pytest.mark.parametrize("name", [p for p in policy.SEARCH_POLICIES if p != "paper"])
def test_each_policy_searches_faster_than_paper_on_the_default_map(name):
    steps = {p: [engine.run(RunParams(robots=8, seed=s, policy=p)).summary()["search_steps"]
                 for s in range(4)] for p in ("paper", name)}
    assert np.median(steps[name]) < 0.7 * np.median(steps["paper"])


def test_a_declared_target_reaches_the_peer_as_the_same_vertex():
    """Targets travel in the link frame (Remark 3.1): the receiver decodes the sender's
    target to the same world vertex, through two private frames."""
    world, robots = engine.build(RunParams(robots=6, seed=2, policy="split"))
    checked = 0
    while not world.done and checked < 30:
        engine.step(world, robots)
        declared = {}  # sender -> its target in the world frame, as it was sent this step
        for i in world.live:
            t = robots[i].policy.target
            if robots[i].stage == 2 and t is not None:
                declared[i] = world.frames[i].to_world(robots[i].grid.vertex(t))
        if world.done:
            break
        for j in sorted(world.live):
            for m in world.inbox(j):
                d = robots[j]._decode(m)
                if d is None or d.target is None:
                    continue
                got = world.frames[j].to_world(robots[j].grid.vertex(d.target))
                want = declared[m.sender]
                assert np.hypot(got[0] - want[0], got[1] - want[1]) < 1e-6
                checked += 1
    assert checked >= 30


def test_a_robot_holds_one_label_object_per_vertex():
    """Decoded and sensed labels are the robot's own objects: its map, its log and every
    peer's ledger share one tuple per vertex (memory, not behaviour)."""
    world, robots = engine.build(RunParams(robots=6, seed=0, policy="paper", max_steps=120))
    engine.drive(world, robots)
    checked = 0
    for r in robots.values():
        mine = {lb: lb for lb in r.robot_map.states}
        held = [lb for ledger in r.peers.values() for lb in ledger.known]
        held += [lb for lb, _ in r.robot_map.log]
        assert held and all(lb in mine for lb in held)
        assert all(mine[lb] is lb for lb in held if lb in r._labels)
        checked += sum(lb in r._labels for lb in held)
    assert checked > 1000

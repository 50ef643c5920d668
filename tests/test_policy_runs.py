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


def test_split_robots_share_the_walls_they_saw_and_only_those():
    """On `apartment` thin walls part free vertices. A split robot keeps, and sends, the
    blocked-edge mask of a vertex only where it saw such a wall (a free neighbour it cannot
    reach); its teammates' sightings reach it over the radio, and its searches cut them."""
    from shapely.geometry import Point

    from trigrid_agent.grid import NEIGHBOUR_OFFSETS
    from trigrid_world.world import segment_in_w

    world, robots = engine.build(RunParams(map="apartment", robots=6, seed=1, policy="split"))
    stood: dict[int, set] = {i: set() for i in robots}
    sent = 0

    def on_step(w, exchange) -> None:
        nonlocal sent
        for i, reply in exchange.replies.items():
            r = robots[i]
            if r.stage == 2 and r.grid is not None:
                stood[i].add(r.grid.label((reply.status.x, reply.status.y)))
            sent += sum(len(m.edges) for m in reply.outbox)

    engine.drive(world, robots, on_step)
    assert world.summary()["complete"]
    free = world.wmap.free
    learnt = 0
    for i, r in robots.items():
        g = world._world_grid(i)
        for v, mask in r.edges.states.items():
            p = g.vertex(v)
            walls = [w for da, db in NEIGHBOUR_OFFSETS
                     if free.covers(Point(w := g.vertex((v[0] + da, v[1] + db))))
                     and not segment_in_w(free, p, w)]
            assert walls, f"robot {i} keeps the mask of {v}, which has no wall beside it"
            for k, (da, db) in enumerate(NEIGHBOUR_OFFSETS):
                u = (v[0] + da, v[1] + db)
                if (mask - 1) >> k & 1 and r.robot_map.get(u) != 1:   # not a blocked vertex
                    assert (v, u) in r.policy.blocked
        learnt += len(set(r.edges.states) - stood[i])
    assert sent > 0
    assert learnt > 0          # walls beside vertices the robot never stood on: a teammate's

import itertools

import numpy as np

from trigrid_agent.messages import BLOCKED, OPEN, VISITED
from trigrid_agent.robot_map import PeerLedger, RobotMap


def test_merge_is_a_per_vertex_maximum_in_any_order():
    rng = np.random.default_rng(3)
    states = [BLOCKED, OPEN, VISITED]
    entries = [((int(rng.integers(5)), int(rng.integers(5))), int(rng.choice(states)))
               for _ in range(40)]
    want: dict = {}
    for lb, s in entries:
        want[lb] = max(want.get(lb, 0), s)
    for perm in itertools.islice(itertools.permutations(range(len(entries))), 5):
        m = RobotMap()
        m.merge(entries[i] for i in perm)
        m.merge(entries)  # twice: idempotent
        assert m.states == want
        assert m.open_count == sum(1 for s in want.values() if s == OPEN)
        assert m.visited_count == sum(1 for s in want.values() if s == VISITED)


def test_states_never_go_down():
    m = RobotMap()
    assert m.mark((0, 0), VISITED)
    assert not m.mark((0, 0), OPEN)
    assert m.get((0, 0)) == VISITED
    assert not m.has_unvisited()
    m.mark((1, 0), OPEN)
    assert m.has_unvisited()
    m.mark((1, 0), VISITED)
    assert not m.has_unvisited()


def test_ledger_resends_until_acknowledged_and_skips_what_the_peer_told_us():
    m = RobotMap()
    peer = PeerLedger()
    m.mark((0, 0), VISITED)
    m.mark((1, 0), OPEN)
    assert peer.delta(m) == {(0, 0): VISITED, (1, 0): OPEN}
    peer.record_sent(5, m)  # message 5 is lost: no ack
    m.mark((2, 0), OPEN)
    assert peer.delta(m) == {(0, 0): VISITED, (1, 0): OPEN, (2, 0): OPEN}
    peer.record_sent(6, m)
    peer.acknowledge(6)
    assert peer.delta(m) == {}
    m.mark((1, 0), VISITED)
    peer.learn([((3, 3), VISITED)])
    m.mark((3, 3), VISITED)
    assert peer.delta(m) == {(1, 0): VISITED}

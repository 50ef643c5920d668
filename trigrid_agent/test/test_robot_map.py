import itertools

import numpy as np
import pytest

from trigrid_agent.messages import BLOCKED, OPEN, VISITED
from trigrid_agent.robot_map import PeerLedger, Raises, RobotMap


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
        r = Raises()                                  # last visits, edge masks, finds
        assert r.merge(entries[i] for i in perm) == len(r.log) and r.merge(entries) == 0
        assert r.states == want


@pytest.mark.parametrize("bad", [0, 4, -1, 2.5])
def test_unknown_states_are_refused_whether_or_not_they_would_raise_the_vertex(bad):
    m = RobotMap()
    m.mark((0, 0), VISITED)
    for label in [(0, 0), (1, 0)]:                   # known, and new to the map
        with pytest.raises(ValueError, match="unknown vertex state"):
            m.mark(label, bad)
        with pytest.raises(ValueError, match="unknown vertex state"):
            m.merge([((2, 0), OPEN), (label, bad)])
    assert m.get((1, 0)) == 0


def test_merge_counts_what_it_raised_and_keeps_the_counts():
    m = RobotMap()
    assert m.merge([((0, 0), OPEN), ((1, 0), OPEN), ((0, 0), BLOCKED)]) == 2
    assert (m.open_count, m.visited_count) == (2, 0)
    assert m.merge([((0, 0), VISITED), ((1, 0), OPEN), ((2, 0), BLOCKED)]) == 2
    assert (m.open_count, m.visited_count) == (1, 1)
    assert [lb for lb, _ in m.log] == [(0, 0), (1, 0), (0, 0), (2, 0)]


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


def test_ledger_sends_each_change_once_resends_what_is_not_acknowledged_in_time():
    m = RobotMap()
    peer = PeerLedger()
    m.mark((0, 0), VISITED)
    m.mark((1, 0), OPEN)
    assert peer.outgoing(m, 5, patience=2) == {(0, 0): VISITED, (1, 0): OPEN}   # message 5
    m.mark((2, 0), OPEN)
    assert peer.outgoing(m, 6, patience=2) == {(2, 0): OPEN}      # only what is new
    peer.acknowledge(6)                                            # 6 arrived, 5 was lost
    assert peer.outgoing(m, 7, patience=2) == {(0, 0): VISITED, (1, 0): OPEN}   # 5 overdue
    assert peer.outgoing(m, 8, patience=2) == {}
    peer.acknowledge(7)
    assert peer.outgoing(m, 10, patience=2) == {}                  # nothing left in flight
    m.mark((1, 0), VISITED)
    peer.learn([((3, 3), VISITED)])
    m.mark((3, 3), VISITED)
    assert peer.outgoing(m, 11, patience=2) == {(1, 0): VISITED}  # not what the peer told us
    assert set(peer.pending) == {11}


def test_ledger_after_a_long_silence_sends_everything_since():
    m = RobotMap()
    peer = PeerLedger()
    m.mark((0, 0), VISITED)
    peer.outgoing(m, 1, patience=2)
    peer.acknowledge(1)
    for i in range(1, 6):                     # the peer is out of range: nothing is sent
        m.mark((i, 0), OPEN)
    assert peer.outgoing(m, 20, patience=2) == {(i, 0): OPEN for i in range(1, 6)}


def test_an_ack_clears_the_message_from_every_record_of_the_link():
    """One ack covers the whole message: its map fragment and its visits, edges and finds."""
    records = {"map": RobotMap(), "visits": Raises(), "edges": Raises(), "finds": Raises()}
    peer = PeerLedger()
    ledgers = {"map": peer, "visits": peer.visits, "edges": peer.edges, "finds": peer.finds}
    for name, record in records.items():
        record.mark((0, 0), VISITED if name == "map" else 3)
        assert ledgers[name].outgoing(record, 5, patience=2) == {(0, 0): record.get((0, 0))}
    peer.acknowledge(5)
    for name, record in records.items():
        assert ledgers[name].pending == {}, name
        assert ledgers[name].outgoing(record, 9, patience=2) == {}, name   # nothing resent

"""A robot's map of the grid, its other raise-only records, and what each peer still lacks.

States only grow: BLOCKED < OPEN < VISITED, so merging two maps is a per-vertex maximum and
the order in which fragments arrive (or whether one arrives twice) does not matter. A vertex
is OPEN when a robot standing next to it saw a free straight edge to it: every OPEN vertex is
reachable on the grid, which is what lets the stop rule (5) be decided from the map alone.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from .grid import Label, LabelMap
from .messages import BLOCKED, OPEN, VISITED

STATES = frozenset((BLOCKED, OPEN, VISITED))


@dataclass
class Raises:
    """A value per vertex that only ever rises, with every raise logged in order.

    Merging two is a per-vertex maximum, so fragments may arrive in any order or twice; the
    log is what a PeerLedger reads to send each raise about once per link. The map's states
    are one (below); a patrol's last visit steps and a target search's finds are others.
    """

    states: dict[Label, int] = field(default_factory=dict)
    log: list[tuple[Label, int]] = field(default_factory=list)  # every raise, in order

    def get(self, label: Label) -> int:
        return self.states.get(label, 0)

    def mark(self, label: Label, value: int) -> bool:
        """Raise a vertex to `value`; False when it already held as much (most marks of a
        step: a robot marks again what it sensed before, so that case costs one lookup)."""
        if value <= self.states.get(label, 0):
            return False
        return self.merge(((label, value),)) > 0

    def merge(self, entries: Iterable[tuple[Label, int]]) -> int:
        """Raise each entry's vertex to its value, in one loop (a robot of a large team takes
        in hundreds of entries a step, nearly all of which it already holds): how many rose."""
        states, log = self.states, self.log
        get, raised = states.get, 0
        for label, value in entries:
            if value > get(label, 0):
                states[label] = value
                log.append((label, value))
                raised += 1
        return raised


@dataclass
class RobotMap(Raises):
    open_count: int = 0
    visited_count: int = 0

    def merge(self, entries: Iterable[tuple[Label, int]]) -> int:
        """Raises.merge, keeping the counts; an unknown state is refused, raise or not."""
        states, log = self.states, self.log
        get, raised = states.get, 0
        for label, state in entries:
            if state not in STATES:
                raise ValueError(f"unknown vertex state {state}")
            old = get(label, 0)
            if state <= old:
                continue
            states[label] = state
            log.append((label, state))
            raised += 1
            self.open_count += (state == OPEN) - (old == OPEN)
            self.visited_count += state == VISITED
        return raised

    def mark(self, label: Label, value: int) -> bool:
        """Raises.mark; an unknown state is refused whether or not it would raise."""
        if value in STATES and value <= self.states.get(label, 0):
            return False
        return self.merge(((label, value),)) > 0

    def has_unvisited(self) -> bool:
        return self.open_count > 0

    def visited(self, label: Label) -> bool:
        return self.states.get(label, 0) == VISITED


@dataclass
class Ledger:
    """What one peer is known to hold of one record, so a fragment carries only what it may
    lack.

    A message carries the raises never sent to this peer, plus those of earlier messages the
    peer has not acknowledged within `patience` steps (lost, as far as we can tell): each
    raise crosses a link about once, instead of once a step until the ack is back, and a
    lost message still costs nothing but a resend. `known` holds what the peer told us itself.
    """

    known: dict[Label, int] = field(default_factory=dict)
    sent_upto: int = 0                              # log entries before this were sent once
    pending: dict[int, list[tuple[int, int]]] = field(default_factory=dict)  # seq -> log ranges

    def outgoing(self, record: Raises, seq: int, patience: int) -> dict[Label, int]:
        """The fragment for message `seq`, recorded as in flight until acknowledged."""
        log, pending = record.log, self.pending
        if len(log) == self.sent_upto and not pending:
            return {}      # nothing new, nothing in flight (a search's finds, quiet links)
        ranges = [(self.sent_upto, len(log))] if len(log) > self.sent_upto else []
        for s in [s for s in pending if seq - s >= patience]:
            ranges += pending.pop(s)
        self.sent_upto = len(log)
        out: dict[Label, int] = {}
        states, known = record.states, self.known
        for lo, hi in ranges:
            for label, state in log[lo:hi]:
                if states[label] == state and known.get(label, 0) < state:
                    out[label] = state
        if ranges:
            self.pending[seq] = ranges
        return out

    def acknowledge(self, seq: int) -> None:
        self.pending.pop(seq, None)

    def learn(self, entries: Iterable[tuple[Label, int]]) -> None:
        known = self.known
        get = known.get
        for label, state in entries:
            if state > get(label, 0):
                known[label] = state


@dataclass
class PeerLedger(Ledger):
    """A peer's link state: its stage, grid and last message, and a Ledger per record (this
    one for the map, and `visits`, `edges`, `finds` for the others)."""

    stage: int = 0                                  # peer's stage, from its last message
    origin: int = 0                                 # peer's grid origin, ditto
    last_seq: int = -1                              # seq of the newest message from the peer
    relabel: LabelMap | None = None                 # its labels as ours, once both are stage 2
    visits: Ledger = field(default_factory=Ledger)
    edges: Ledger = field(default_factory=Ledger)
    finds: Ledger = field(default_factory=Ledger)

    def acknowledge(self, seq: int) -> None:
        self.pending.pop(seq, None)
        for ledger in (self.visits, self.edges, self.finds):
            if ledger.pending:  # most records of most runs send nothing
                ledger.pending.pop(seq, None)

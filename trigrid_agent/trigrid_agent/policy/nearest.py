"""`nearest`: eq. (4) while a neighbour is unvisited; otherwise a step along a shortest path
over the robot's own map to the nearest unvisited vertex it knows (the rule of Yang & Savkin's
follow-up and of frontier exploration), instead of eq. (4)'s random step.

The plan is kept while the map is unchanged and its next hop is reachable, so a robot walking
through visited vertices does not search its map every step. Completion is certain, not only
almost sure: between two changes of the map (finitely many) every step shortens the way to a
known unvisited vertex, and reaching one changes the map. A robot walled in with what it has
visited (`paths.enclosed`) stops: what it knows unvisited lies beyond its reach.
"""

from __future__ import annotations

import numpy as np

from ..grid import NEIGHBOUR_OFFSETS, Label
from . import paths
from .base import Policy, View


class Nearest(Policy):
    name = "nearest"

    def __init__(self, rng: np.random.Generator, me: int = 0, team: int = 1) -> None:
        super().__init__(rng, me, team)
        self.reset()

    def reset(self) -> None:
        self.plan: list[Label] = []
        self.planned_at = -1          # map log length when the plan was made
        self.blocked = paths.Cut()

    @property
    def target(self) -> Label | None:
        return self.plan[-1] if self.plan else None

    def note_edges(self, view: View) -> None:
        for w in view.unreachable:
            self.blocked.add(view.here, w)

    def pick_unvisited(self, view: View, unvisited: list[Label]) -> Label:
        """Eq. (4) among unvisited neighbours: uniformly at random."""
        return self.draw(unvisited)

    def choose(self, view: View) -> Label | None:
        self.note_edges(view)
        m = view.robot_map
        if not m.has_unvisited():
            self.plan = []
            return None                                   # eq. (5)
        ordered = sorted(view.candidates)
        unvisited = [c for c in ordered if not m.visited(c)]
        if unvisited:
            self.plan = []
            return self.pick_unvisited(view, unvisited)
        return self.follow(view)

    def follow(self, view: View) -> Label | None:
        """The next hop towards the nearest known unvisited vertex."""
        m = view.robot_map
        stale = (
            not self.plan
            or self.planned_at != len(m.log)
            or self.plan[0] not in view.candidates
            or m.visited(self.plan[-1])
        )
        if stale:
            order = tuple(NEIGHBOUR_OFFSETS[i] for i in self.rng.permutation(6))
            self.plan = paths.nearest_open(m, view.here, self.blocked, order) or []
            self.planned_at = len(m.log)
        if self.plan and self.plan[0] in view.candidates:
            return self.plan.pop(0)
        self.plan = []
        if paths.enclosed(m, view.here, self.blocked):
            # Walled in with what it has visited (a robot that woke in a pocket of W): what
            # it knows unvisited it can never reach, so it stops, as eq. (5) would, until
            # its map changes (a target search needs this to end).
            return None
        # No way known (only while the sensing of a gap catches up): a random step, as eq. (4).
        return self.any_neighbour(view)

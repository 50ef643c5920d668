"""`spread`: `nearest`, and among unvisited neighbours the one farthest from the robots the
robot perceives (by range and bearing): a repulsion that fans a team out instead of letting
it sweep one frontier together."""

from __future__ import annotations

import math

from ..grid import Label
from .base import View
from .nearest import Nearest


class Spread(Nearest):
    name = "spread"

    def pick_unvisited(self, view: View, unvisited: list[Label]) -> Label:
        if not view.others:
            return super().pick_unvisited(view, unvisited)
        pts = [view.grid.vertex(c) for c in unvisited]
        clearance = [min(math.hypot(p[0] - o[0], p[1] - o[1]) for o in view.others.values())
                     for p in pts]
        best = max(clearance)
        tied = [c for c, d in zip(unvisited, clearance, strict=True)
                if d >= best - 1e-9 * view.grid.side]
        return self.draw(tied)

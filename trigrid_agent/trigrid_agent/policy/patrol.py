"""Patrol policies of the multi-agent patrolling literature (Machado et al. 2002): a patrol has
no stop rule, so these are for `mode: patrol` only.

`random` is eq. (4) without eq. (5): the paper's draw among unvisited neighbours, and with none
left a uniformly random neighbour — the moves `paper` makes in a patrol, under the name the
patrolling literature gives them. `conscientious` moves to the neighbour whose last visit, as
far as the robot knows, is oldest; the robots share their last visits over the radio (merged
by maximum, like map states), so "as far as it knows" includes what its peers within rc did.
"""

from __future__ import annotations

from ..grid import Label
from .base import Policy, View
from .paper import Paper


class Random(Paper):
    name = "random"
    modes = ("patrol",)


class Conscientious(Policy):
    name = "conscientious"
    modes = ("patrol",)
    uses_visits = True

    def choose(self, view: View) -> Label | None:
        if not view.candidates:
            return None
        ordered = sorted(view.candidates)
        age = [view.visits.get(c, 0) for c in ordered]  # 0: never visited, the oldest
        oldest = min(age)
        options = [c for c, a in zip(ordered, age, strict=True) if a == oldest]
        return self.draw(options)

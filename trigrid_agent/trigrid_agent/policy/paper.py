"""The paper's stage-2 rule, kept bit for bit: eq. (4) and the stop rule (5)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..grid import Label
from ..messages import VISITED
from ..robot_map import RobotMap
from .base import Policy, View


def choose_next(
    candidates: Sequence[Label], robot_map: RobotMap, rng: np.random.Generator
) -> Label | None:
    """Where a robot goes from its vertex; None to stay.

    candidates: the neighbouring vertices reachable along a free edge (aleph(p)).
    Eq. (4): a uniformly random unvisited candidate if there is one, else a uniformly random
    candidate. Eq. (5): stay when the map holds no unvisited vertex at all.
    """
    if not candidates:
        return None
    ordered = sorted(candidates)  # the draw depends only on the set, not on arrival order
    state = robot_map.states.get
    unvisited = [c for c in ordered if state(c) != VISITED]
    if unvisited:
        return unvisited[int(rng.integers(len(unvisited)))]
    if not robot_map.has_unvisited():
        return None
    return ordered[int(rng.integers(len(ordered)))]


class Paper(Policy):
    name = "paper"

    def choose(self, view: View) -> Label | None:
        return choose_next(view.candidates, view.robot_map, self.rng)

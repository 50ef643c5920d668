"""Stage 1: consensus on the grid (eq. 1) and the decentralized rule for when it is agreed.

The paper runs stage 1 "until the robots are located at the desired places" (k = 6 in its
run) but gives no rule a robot can check alone. Ours: a robot counts a step as settled when
its own update moved (theta, q) by less than `tolerance`, it did not move, and every neighbour
it heard from holds a grid within `tolerance` of its own; after `agree_steps` settled steps in
a row it freezes its grid and starts stage 2. With a connected radio graph, neighbours within
tolerance bound the team's spread by diameter * tolerance.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .grid import Grid, mean_heading


def average(own: Grid, others: Sequence[Grid]) -> Grid:
    """Eq. (1): the mean of the robot's own and its neighbours' grid variables.

    q is averaged as a point; theta on 6*theta (see grid.mean_heading).
    """
    grids = [own, *others]
    theta = mean_heading(g.theta for g in grids)
    qx = float(np.mean([g.qx for g in grids]))
    qy = float(np.mean([g.qy for g in grids]))
    return Grid(theta, qx, qy, own.side)


def within(a: Grid, b: Grid, tolerance: float) -> bool:
    """Grids equal up to `tolerance` (radians for theta, grid sides for q)."""
    dtheta, dq = a.distance_to(b)
    return dtheta <= tolerance and dq <= tolerance * a.side


@dataclass
class Agreement:
    """Counts consecutive settled steps; see the module docstring for the rule."""

    tolerance: float = 1e-6
    agree_steps: int = 3
    need_neighbours: bool = True
    settled: int = 0

    def update(self, before: Grid, after: Grid, heard: Sequence[Grid], moved: float) -> bool:
        ok = (
            within(before, after, self.tolerance)
            and moved <= self.tolerance * before.side
            and all(within(before, g, self.tolerance) for g in heard)
            and (bool(heard) or not self.need_neighbours)
        )
        self.settled = self.settled + 1 if ok else 0
        return self.settled >= self.agree_steps

"""What a stage-2 policy sees at a vertex, and the interface every policy implements.

A policy only ever sees what its robot knows: its own map (grid labels of its own grid), the
free neighbours it can reach now, the neighbours it perceives by range and bearing, and what
peers within rc told it over the radio (their targets, re-expressed in its labels). Every
policy keeps the stop rule (5): with no unvisited vertex in the map, the robot stays.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..grid import Grid, Label, Point
from ..robot_map import RobotMap


@dataclass
class View:  # made every robot step: not frozen (see messages.py)
    here: Label
    candidates: tuple[Label, ...]        # free neighbours with a free edge: aleph(p)
    robot_map: RobotMap
    grid: Grid                           # the robot's own grid (own frame)
    unreachable: tuple[Label, ...] = ()  # free neighbours whose edge leaves W
    others: dict[int, Point] = field(default_factory=dict)  # robots within rc, own frame
    claims: dict[int, Label] = field(default_factory=dict)  # peers' targets, our labels
    step: int = 0                        # the step clock, which every robot shares
    visits: Mapping[Label, int] = field(default_factory=dict)  # last visits, if shared
    edges: Mapping[Label, int] = field(default_factory=dict)   # 1 + blocked mask, if shared


class Policy:
    """Base class: choose where to go next; None to stop (eq. 5), `view.here` to wait."""

    name = ""
    modes: tuple[str, ...] = ("search", "patrol")  # a search policy patrols by eq. (4) alone
    uses_visits = False  # the robot keeps last visits and shares them over the radio
    uses_edges = False   # the robot keeps visited vertices' blocked edges and shares them:
    edges_everywhere = True  # every visited vertex's, or (False) only where it saw a wall

    def __init__(self, rng: np.random.Generator, me: int = 0, team: int = 1) -> None:
        self.rng = rng
        self.me = me      # the robot's own id: ties between robots go to the lower id
        self.team = team  # robots in the team; ids are 1..team

    def choose(self, view: View) -> Label | None:
        raise NotImplementedError

    def draw(self, options: list[Label]) -> Label:
        """One of `options`, uniformly, from the robot's own stream (one draw)."""
        return options[int(self.rng.integers(len(options)))]

    def any_neighbour(self, view: View) -> Label | None:
        """A uniformly random reachable neighbour (eq. 4's draw): the same for the same set
        whatever its order; None, with no draw, when there is none."""
        return self.draw(sorted(view.candidates)) if view.candidates else None

    @property
    def target(self) -> Label | None:
        """The vertex the robot is heading for, for peers to read (None: none declared)."""
        return None

    def reset(self) -> None:
        """The robot adopted another grid: labels of the old one mean nothing now."""

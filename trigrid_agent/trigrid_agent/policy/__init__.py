"""Stage-2 policies: where a robot on the common grid goes next.

Each is a pure module; `make(name, rng)` builds one robot's policy. The search policies keep
the stop rule (5) and patrol by eq. (4) alone; the patrol policies (patrol.py, cycle.py) are
for a patrol only.
"""

from __future__ import annotations

import numpy as np

from .base import Policy, View
from .cycle import Cycle
from .nearest import Nearest
from .paper import Paper
from .patrol import Conscientious, Random
from .split import Split
from .spread import Spread

REGISTRY: dict[str, type[Policy]] = {
    p.name: p for p in (Paper, Nearest, Spread, Split, Random, Conscientious, Cycle)}
POLICIES: tuple[str, ...] = tuple(REGISTRY)
SEARCH_POLICIES: tuple[str, ...] = tuple(n for n, p in REGISTRY.items() if "search" in p.modes)


def check(name: str, mode: str | None = None) -> str:
    """The name, or a ValueError that lists the choices (for `mode`, when given)."""
    if name not in REGISTRY:
        raise ValueError(f"unknown policy {name!r}: choose one of {', '.join(POLICIES)}")
    if mode is not None and mode not in REGISTRY[name].modes:
        fits = [n for n, p in REGISTRY.items() if mode in p.modes]
        raise ValueError(f"policy {name!r} is for --mode {'/'.join(REGISTRY[name].modes)}, "
                         f"not {mode}: choose one of {', '.join(fits)}")
    return name


def make(name: str, rng: np.random.Generator, me: int = 0, team: int = 1) -> Policy:
    """Robot `me`'s policy (of a team of `team`), drawing from the robot's own generator."""
    return REGISTRY[check(name)](rng, me, team)


__all__ = ["POLICIES", "SEARCH_POLICIES", "Policy", "View", "check", "make"]

"""Stage-2 policies: where a robot on the common grid goes next.

Each is a pure module; `make(name, rng)` builds one robot's policy. All keep the stop rule (5).
"""

from __future__ import annotations

import numpy as np

from .base import Policy, View
from .nearest import Nearest
from .paper import Paper
from .split import Split
from .spread import Spread

REGISTRY: dict[str, type[Policy]] = {p.name: p for p in (Paper, Nearest, Spread, Split)}
POLICIES: tuple[str, ...] = tuple(REGISTRY)


def check(name: str) -> str:
    """The name, or a ValueError that lists the choices."""
    if name not in REGISTRY:
        raise ValueError(f"unknown policy {name!r}: choose one of {', '.join(POLICIES)}")
    return name


def make(name: str, rng: np.random.Generator, me: int = 0) -> Policy:
    """Robot `me`'s policy, drawing from the robot's own generator."""
    return REGISTRY[check(name)](rng, me)


__all__ = ["POLICIES", "Policy", "View", "check", "make"]

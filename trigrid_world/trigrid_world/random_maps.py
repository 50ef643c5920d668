"""Random maps with obstacles, for the theorem tests and the study (bench/study.py).

A map is a random star-shaped region with a few random convex obstacles; draws whose free
space would be invalid (split, obstacles outside) are redrawn, so every map returned loads.
"""

from __future__ import annotations

import math

import numpy as np
import yaml
from shapely.geometry import MultiPoint

from trigrid_agent.robot import Robot, RobotParams

from .mapfile import MapError, WorldMap, parse
from .world import World, WorldConfig


def _star(rng: np.random.Generator, cx: float, cy: float, r: float, n: int) -> list[list[float]]:
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    radii = r * rng.uniform(0.55, 1.0, n)
    return [[round(float(cx + a * math.cos(t)), 3), round(float(cy + a * math.sin(t)), 3)]
            for t, a in zip(angles, radii, strict=True)]


def random_map_text(rng: np.random.Generator, name: str = "random") -> str:
    r = float(rng.uniform(5, 12))
    boundary = _star(rng, 0.0, 0.0, r, int(rng.integers(5, 11)))
    obstacles = []
    for _ in range(int(rng.integers(0, 5))):
        cx, cy = rng.uniform(-0.5 * r, 0.5 * r, 2)
        size = float(rng.uniform(0.6, 0.18 * r))
        pts = rng.uniform(-size, size, (int(rng.integers(3, 7)), 2)) + (cx, cy)
        hull = MultiPoint([tuple(p) for p in pts]).convex_hull
        if hull.geom_type == "Polygon" and hull.area > 0.2:
            obstacles.append([[round(float(x), 3), round(float(y), 3)]
                              for x, y in list(hull.exterior.coords)[:-1]])
    side = float(rng.choice([0.8, 1.0, 1.0, 1.5]))
    rs = float(rng.choice([side / math.sqrt(3), side, 1.3 * side]))
    rc = float(math.sqrt(3) * rs * rng.uniform(1.0, 1.6))
    return yaml.safe_dump({
        "name": name, "boundary": boundary, "obstacles": obstacles,
        "grid": {"side": round(side, 6)},
        "robots": {"sensing_range": round(rs, 6), "comm_range": round(rc + 1e-6, 6)},
    }, sort_keys=False)


def random_map(rng: np.random.Generator, name: str = "random") -> WorldMap:
    for _ in range(1000):
        try:
            return parse(random_map_text(rng, name), name)
        except MapError:
            continue
    raise RuntimeError("could not draw a valid random map")


def random_run(rng: np.random.Generator, max_robots: int, seed: int | None = None,
               max_steps: int = 50_000, name: str = "random",
               policy: str = "paper") -> tuple[World, dict[int, Robot]]:
    """A random map, a team of 1..max_robots and a seed, ready to step.

    Draws again until the team fits on the map.
    """
    while True:
        wmap = random_map(rng, name)
        n = int(rng.integers(1, max_robots + 1))
        s = int(rng.integers(1_000_000)) if seed is None else seed
        try:
            world = World(wmap, WorldConfig(robots=n, seed=s, max_steps=max_steps))
        except MapError:
            continue
        robots = {i: Robot(i, RobotParams(side=wmap.side, team_size=n, policy=policy), s)
                  for i in world.robot_ids}
        return world, robots

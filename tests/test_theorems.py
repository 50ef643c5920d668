"""Theorems 3.1 and 3.2 on random maps with obstacles, random team sizes, seeds and frames."""

import numpy as np
import pytest

from trigrid_agent.grid import heading_difference
from trigrid_agent.robot import Robot, RobotParams
from trigrid_world.mapfile import MapError
from trigrid_world.random_maps import random_map
from trigrid_world.world import World, WorldConfig


@pytest.mark.parametrize("case", range(30))
def test_random_map_consensus_then_complete_search(case):
    rng = np.random.default_rng([2026, case])
    while True:
        wmap = random_map(rng, f"random-{case}")
        n = int(rng.integers(1, 13))
        try:
            world = World(wmap, WorldConfig(robots=n, seed=case, max_steps=50_000))
            break
        except MapError:
            continue
    robots = {i: Robot(i, RobotParams(side=wmap.side, team_size=n), case)
              for i in world.robot_ids}
    while not world.done:
        world.advance({i: robots[i].step(world.observation(i), world.inbox(i))
                       for i in sorted(world.live)})
    s = world.summary()
    assert s["complete"], (s["end_reason"], wmap.text)
    assert world.visited == world.vertices
    ref = world.reference
    for i in world.robot_ids:
        assert heading_difference(world._world_grid(i).theta, ref.theta) < 1e-4

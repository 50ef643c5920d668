"""Theorems 3.1 and 3.2 on random maps with obstacles, random team sizes, seeds and frames."""

import numpy as np
import pytest

from trigrid_agent.grid import heading_difference
from trigrid_agent.policy import SEARCH_POLICIES as POLICIES
from trigrid_world.engine import drive
from trigrid_world.random_maps import random_run


@pytest.mark.parametrize("policy", POLICIES)
@pytest.mark.parametrize("case", range(30))
def test_random_map_consensus_then_complete_search(case, policy):
    """Every policy, on the same 30 random maps, teams and seeds."""
    world, robots = random_run(np.random.default_rng([2026, case]), max_robots=12, seed=case,
                               policy=policy)
    drive(world, robots)
    s = world.summary()
    assert s["complete"], (s["end_reason"], world.wmap.text)
    assert world.visited == world.vertices
    assert s["search_steps"] >= s["lower_bound"]  # a bound no run beats
    ref = world.reference
    for i in world.robot_ids:
        assert heading_difference(world._world_grid(i).theta, ref.theta) < 1e-4

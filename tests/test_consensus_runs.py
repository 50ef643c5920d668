"""Theorem 3.1 on whole runs of the direct engine: private frames, one grid."""

import pytest

from trigrid_agent.grid import heading_difference
from trigrid_world import engine
from trigrid_world.params import RunParams


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("robots", [2, 5, 12])
def test_theorem_3_1_consensus_on_one_grid_from_private_frames(seed, robots):
    """Random starts (connected at k=0), random private frames and headings: one grid."""
    params = RunParams(map="paper_like", robots=robots, seed=seed, max_steps=400)
    world, bots = engine.build(params)
    while not world.done and world.consensus_steps is None:
        world.advance({i: bots[i].step(world.observation(i), world.inbox(i))
                       for i in sorted(world.live)})
    assert world.consensus_steps is not None, "stage 1 never agreed"
    ref = world.reference
    for i in world.robot_ids:
        g = world._world_grid(i)
        assert heading_difference(g.theta, ref.theta) < 1e-4
        assert ref.offset_from_vertex(g.q) < 1e-4
    assert world.grid_spread() < 1e-4
    # a robot whose last stage-1 step was refused stands off the grid; its first stage-2 step
    # puts it on a vertex of the common grid, and then every robot stands on one (eq. 2)
    off = [i for i in world.robot_ids if ref.offset_from_vertex(world.positions[i]) >= 1e-2]
    assert all(not world.moved[i] for i in off)
    world.advance({i: bots[i].step(world.observation(i), world.inbox(i))
                   for i in sorted(world.live)})
    for i in world.robot_ids:
        assert ref.offset_from_vertex(world.positions[i]) < 1e-2

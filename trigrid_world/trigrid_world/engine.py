"""The direct engine: the world and the robots stepped by plain function calls, no DDS.

It calls World and Robot exactly as the ROS nodes do, so a run here is step for step the
run the ROS path gives for the same parameters; sweeps and tests use it for speed.
"""

from __future__ import annotations

from collections.abc import Callable

from trigrid_agent.messages import StepReply
from trigrid_agent.robot import Robot

from .params import RunParams
from .world import World

StepHook = Callable[[World, dict[int, StepReply]], None]


def build(params: RunParams) -> tuple[World, dict[int, Robot]]:
    wmap = params.world_map()
    world = World(wmap, params.world_config())
    rparams = params.robot_params(wmap)
    robots = {i: Robot(i, rparams, params.seed) for i in world.robot_ids}
    return world, robots


def run(params: RunParams, on_step: StepHook | None = None) -> World:
    world, robots = build(params)
    while not world.done:
        replies = {
            i: robots[i].step(world.observation(i), world.inbox(i)) for i in sorted(world.live)
        }
        world.advance(replies)
        if on_step is not None:
            on_step(world, replies)
    return world

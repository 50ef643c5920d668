"""The direct engine: the world and the robots stepped by plain function calls, no DDS.

It calls World and Robot exactly as the ROS nodes do, so a run here is step for step the
run the ROS path gives for the same parameters; sweeps and tests use it for speed.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from trigrid_agent.messages import Observation, RadioMessage, StepReply
from trigrid_agent.robot import Robot

from .params import RunParams
from .world import World


@dataclass(frozen=True)
class Exchange:
    """Everything that crossed between the world and the robots in one step."""

    observations: dict[int, Observation]
    inboxes: dict[int, list[RadioMessage]]
    replies: dict[int, StepReply]


StepHook = Callable[[World, Exchange], None]


def build(params: RunParams, unlimited_radio: bool = False) -> tuple[World, dict[int, Robot]]:
    """The world and its robots, before the first step.

    `unlimited_radio`: the team placed as the map's rc places it, then a radio that reaches
    every robot from anywhere on the map, stage 1 included: the benches' yardstick of what
    the range costs a policy. Robots hold no rc (they know only what they hear), so the
    world's map alone changes."""
    wmap = params.world_map()
    world = World(wmap, params.world_config())
    if unlimited_radio:
        x0, y0, x1, y1 = wmap.free.bounds
        world.wmap = wmap.with_params(
            comm_range=wmap.comm_range + 2 * math.hypot(x1 - x0, y1 - y0))
    rparams = params.robot_params(wmap)
    robots = {i: Robot(i, rparams, params.seed) for i in world.robot_ids}
    return world, robots


@contextmanager
def collector_paused() -> Iterator[None]:
    """CPython's cyclic garbage collector paused while a run steps, and restored after.

    A step makes no reference cycles (test_engine holds every mode and policy to that), so
    reference counting alone frees whatever a step drops; the collector would find nothing
    and only re-scan the maps and caches the run keeps growing: about 8 % of a 12-robot
    run's CPU on 2,000 vertices, 30 % of a 200-robot run's on 20,000. Nested pauses leave
    the outermost caller's setting in place.

    On the way out, whatever the run left alive moves to the oldest generation unscanned
    (freeze, then unfreeze): otherwise the first allocation after the pause would scan every
    object the run made and kept, its whole world, as young, to find nothing (31-51 ms after
    a 1,000-step run of 12 robots on 2,000 vertices, 5 % of it). Garbage cycles made before
    the pause are collected as usual, only by a full collection."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.freeze()
            gc.unfreeze()
            gc.enable()


def through_stage1(params: RunParams) -> tuple[World, dict[int, Robot]]:
    """Built and stepped until T^, its lower bound and the robots' stage-2 starts are known
    (or the run ended first): where the yardsticks of bench/policies.py take over."""
    world, robots = build(params)
    with collector_paused():
        while not world.vertices and not world.done:
            step(world, robots)
    return world, robots


def step(world: World, robots: dict[int, Robot]) -> Exchange:
    live = sorted(world.live)
    world.sense_ahead(live)
    obs = {i: world.observation(i) for i in live}
    inboxes = {i: world.inbox(i) for i in live}
    replies = {i: robots[i].step(obs[i], inboxes[i]) for i in live}
    world.advance(replies)
    return Exchange(obs, inboxes, replies)


def drive(world: World, robots: dict[int, Robot], on_step: StepHook | None = None) -> World:
    """Step until the world says the run is over."""
    with collector_paused():
        while not world.done:
            exchange = step(world, robots)
            if on_step is not None:
                on_step(world, exchange)
    return world


def run(params: RunParams, on_step: StepHook | None = None) -> World:
    return drive(*build(params), on_step)

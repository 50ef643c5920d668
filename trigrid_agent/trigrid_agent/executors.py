"""The executor every trigrid node spins in.

rclpy's SingleThreadedExecutor rebuilds its wait set from every entity of every node on each
`spin_once` (a node brings six parameter services besides its topics), in Python; at a few
dozen messages a step that was most of a ROS step's wall time. Jazzy's rclpy ships the C++
EventsExecutor (`rclpy.experimental`), which dispatches callbacks as events arrive. It is the
default; `TRIGRID_EXECUTOR=single` goes back to the SingleThreadedExecutor.
"""

from __future__ import annotations

import os
import typing

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor

CHOICES = ("events", "single")


def make(context: Context | None = None) -> Executor:
    kind = os.environ.get("TRIGRID_EXECUTOR", "events") or "events"
    if kind not in CHOICES:
        raise ValueError(f"TRIGRID_EXECUTOR={kind!r}: one of {', '.join(CHOICES)}")
    if kind == "single":
        return SingleThreadedExecutor(context=context)
    # rclpy.experimental.EventsExecutor() is this and faulthandler.enable(), which raises
    # when stderr is no file (a captured stderr, as under pytest): build it the same way
    # without that.
    from rclpy.impl.implementation_singleton import rclpy_implementation

    ctx = context or rclpy.get_default_context()
    ex = rclpy_implementation.EventsExecutor(ctx)
    ctx.on_shutdown(ex.wake)
    return typing.cast(Executor, ex)

"""Shared fixtures. The suite runs inside scripts/env.sh (scripts/test does that)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TRIGRID = ROOT / "scripts" / "trigrid"


@pytest.fixture
def ros_context() -> Iterator[object]:
    """An rclpy context on a ROS domain no other trigrid run or test holds."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from trigrid_world.launcher import private_domain, ros_env

    with private_domain() as domain:
        saved = dict(os.environ)
        os.environ.update(ros_env(domain))
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
        try:
            yield ctx
        finally:
            ctx.try_shutdown()
            os.environ.clear()
            os.environ.update(saved)


def write_map(path: Path, text: str) -> Path:
    path.write_text(text)
    return path

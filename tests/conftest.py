"""Shared fixtures. The suite runs inside scripts/env.sh (scripts/test does that)."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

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


def bench_module(name: str) -> ModuleType:
    """A script of bench/ imported as a module, so tests can call its functions."""
    spec = importlib.util.spec_from_file_location(f"bench_{name}", ROOT / "bench" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_map(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def direct_and_ros(tmp_path: Path, args: list[str]) -> dict[str, dict]:
    """The summaries of `trigrid run ARGS` with the direct engine and with in-process ROS
    nodes (both must succeed), by engine name; the ROS run's bag is tmp_path/ros/bag."""
    out = {}
    for name, extra in (("direct", ["--engine", "direct"]), ("ros", ["--in-process"])):
        r = subprocess.run([str(TRIGRID), "run", *args, *extra, "--out", str(tmp_path / name),
                            "--quiet", "--no-plot"], capture_output=True, text=True,
                           timeout=300)
        assert r.returncode == 0, r.stderr
        out[name] = json.loads((tmp_path / name / "summary.json").read_text())
    return out

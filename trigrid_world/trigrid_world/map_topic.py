"""`--map topic:/map`: take the map a running map_server (or SLAM) publishes.

The map is read once, on the caller's own ROS graph (its ROS_DOMAIN_ID, not a run's private
one), with the QoS map_server publishes with (reliable, transient local: a late subscriber
still gets the last map), then turned into W like a map_server file and written as a polygon
map file, which the run uses from then on. Discovery stays on this machine unless the caller
set ROS_AUTOMATIC_DISCOVERY_RANGE itself.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np

from . import occupancy
from .mapfile import MapError

PREFIX = "topic:"


def is_topic(spec: str | None) -> bool:
    return bool(spec) and str(spec).startswith(PREFIX)


def _file_name(topic: str) -> str:
    """/a/map -> a_map: the received map's name and file stem."""
    return topic.strip("/").replace("/", "_") or "map"


def grid_values(width: int, height: int, resolution: float, x: float, y: float,
                qz: float, qw: float, data: list[int]) -> tuple[np.ndarray, float,
                                                               tuple[float, float, float]]:
    """(occupancy values with row 0 the lowest, resolution, origin pose) of an OccupancyGrid's
    fields; its data is row-major from the origin cell, as map_server fills it."""
    if width < 1 or height < 1 or len(data) != width * height:
        raise MapError(f"the OccupancyGrid is {width} x {height} cells but holds {len(data)} "
                       "values")
    if not (math.isfinite(resolution) and resolution > 0):
        raise MapError(f"the OccupancyGrid's resolution must be positive, got {resolution}")
    values = np.asarray(data, dtype=np.int16).reshape(height, width)
    return values, float(resolution), (float(x), float(y), 2.0 * math.atan2(qz, qw))


def receive(spec: str, timeout: float) -> str:
    """The map on topic `spec` (topic:/name) as polygon map YAML text."""
    import rclpy
    from nav_msgs.msg import OccupancyGrid
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    topic = spec[len(PREFIX):]
    if not topic.startswith("/") or len(topic) < 2:
        raise MapError(f"--map {spec}: give an absolute topic name, e.g. topic:/map")
    saved = dict(os.environ)
    if "ROS_AUTOMATIC_DISCOVERY_RANGE" not in os.environ:
        from .launcher import ros_env

        env = ros_env(int(os.environ.get("ROS_DOMAIN_ID", "0")))
        os.environ.update({k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE",
                                               "FASTRTPS_DEFAULT_PROFILES_FILE")})
    ctx = rclpy.Context()
    got: list[OccupancyGrid] = []
    try:
        rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node("trigrid_map_reader", context=ctx)
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(OccupancyGrid, topic, got.append, qos)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        deadline = time.monotonic() + timeout
        while not got and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
    finally:
        ctx.try_shutdown()
        os.environ.clear()
        os.environ.update(saved)
    if not got:
        raise MapError(f"no nav_msgs/OccupancyGrid arrived on {topic} within {timeout:g} s "
                       f"(ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')}): is map_server "
                       "running and publishing it?")
    m = got[-1]
    o = m.info.origin
    values, res, pose = grid_values(m.info.width, m.info.height, m.info.resolution,
                                    o.position.x, o.position.y, o.orientation.z,
                                    o.orientation.w, list(m.data))
    try:
        w = occupancy.free_region(values, res, pose)
    except occupancy.OccupancyError as exc:
        raise MapError(str(exc)) from None
    return occupancy.to_map_yaml(w, _file_name(topic))


def materialise(spec: str, timeout: float, directory: Path) -> Path:
    """Receive the map and write it to a file in `directory`; the file's path."""
    text = receive(spec, timeout)
    path = directory / f"{_file_name(spec[len(PREFIX):])}.yaml"
    path.write_text(text)
    return path

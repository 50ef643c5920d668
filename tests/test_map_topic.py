"""`--map topic:/map`: a publisher node here plays map_server (reliable, transient local, the
map sent once before trigrid starts), and the run takes its OccupancyGrid as W."""

from __future__ import annotations

import json
import math
import os
import subprocess

import numpy as np
import pytest
import rclpy
from nav_msgs.msg import OccupancyGrid
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from shapely.geometry import Point

from conftest import TRIGRID
from trigrid_world.map_topic import grid_values
from trigrid_world.mapfile import MapError, parse


def occupancy_grid(values: np.ndarray, res: float, x: float, y: float, yaw: float = 0.0):
    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.info.resolution = res
    m.info.height, m.info.width = values.shape
    m.info.origin.position.x, m.info.origin.position.y = x, y
    m.info.origin.orientation.z, m.info.origin.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    m.data = [int(v) for v in values.ravel()]
    return m


def two_rooms() -> np.ndarray:
    v = np.zeros((40, 60), np.int8)              # row 0 is the lowest row, as in the message
    v[:, 28:31] = 100
    v[15:25, 28:31] = 0                           # a door
    v[:3, :] = -1                                 # unknown along the bottom
    v[30:34, 5:9] = 100                           # a crate, high in the left room
    return v


def test_a_run_takes_w_from_a_published_occupancy_grid(ros_context, tmp_path):
    node = rclpy.create_node("fake_map_server", context=ros_context)
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = node.create_publisher(OccupancyGrid, "/map", qos)
    pub.publish(occupancy_grid(two_rooms(), 0.1, -2.0, 1.0))   # before trigrid subscribes
    out = tmp_path / "run"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--map", "topic:/map",
                        "--robots", "3", "--seed", "1", "--policy", "split", "--side", "0.4",
                        "--sensing-range", "0.4", "--comm-range", "1.2", "--out", str(out),
                        "--no-plot"], env=dict(os.environ), capture_output=True, text=True,
                       timeout=180)
    node.destroy_node()
    assert r.returncode == 0, r.stderr
    assert "grid vertices" in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"]
    wmap = parse((out / "map.yaml").read_text(), "map.yaml")
    free = two_rooms() == 0                       # one part: the rooms join at the door
    for row in range(40):                         # W is the free cells, cell by cell
        for col in range(60):
            inside = wmap.free.covers(Point(-2.0 + (col + 0.5) * 0.1, 1.0 + (row + 0.5) * 0.1))
            assert inside == bool(free[row, col]), (row, col)
    assert (wmap.side, wmap.sensing_range, wmap.comm_range) == (0.5, 0.5, 2.0)  # the map's
    assert summary["vertices"] > 30


def test_no_map_on_the_topic_is_one_line_exit_2_nothing_written(ros_context, tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--map", "topic:/nomap",
                        "--map-timeout", "1.5", "--out", str(out)], env=dict(os.environ),
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.startswith("trigrid: no nav_msgs/OccupancyGrid arrived on /nomap")
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_grid_fields_are_checked_and_yaw_is_read_from_the_quaternion():
    values, res, pose = grid_values(3, 2, 0.05, 1.0, 2.0, math.sin(0.3), math.cos(0.3),
                                    [0] * 6)
    assert values.shape == (2, 3) and res == 0.05
    assert pose == pytest.approx((1.0, 2.0, 0.6))
    with pytest.raises(MapError, match="holds 5 values"):
        grid_values(3, 2, 0.05, 0, 0, 0, 1, [0] * 5)
    with pytest.raises(MapError, match="resolution must be positive"):
        grid_values(3, 2, 0.0, 0, 0, 0, 1, [0] * 6)

"""The run as a scene any ROS viewer draws (Foxglove, RViz): standard messages in one `world`
frame, stamped on the step clock (step k = k s of sim time), beside trigrid's own topics.

    /trigrid/scene/map   visualization_msgs/MarkerArray, latched: region and obstacles
    /trigrid/scene       visualization_msgs/MarkerArray, every step: the robots with their
                         ids (coloured by stage, grey when lost), the radio links of the step,
                         the vertices first visited in the step (they accumulate), and every
                         KEYFRAME steps all of T^ coloured visited / unvisited, so a viewer
                         that jumps into the middle of a bag has the picture within that many
                         steps
    /robot_i/pose        geometry_msgs/PoseStamped: where robot i is

Both engines record these from the World, so bags of the direct engine and of ROS runs show
the same scene.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from functools import lru_cache
from typing import NamedTuple

from visualization_msgs.msg import Marker

from trigrid_agent import topics, wire_size
from trigrid_agent.messages import SEARCH

from .world import World

FRAME = topics.WORLD_FRAME
SCENE = "/trigrid/scene"
SCENE_MAP = "/trigrid/scene/map"
KEYFRAME = 50

RGBA = tuple[float, float, float, float]   # std_msgs/ColorRGBA
XY = tuple[float, float]
GREY: RGBA = (0.55, 0.55, 0.55, 1.0)
LIGHT: RGBA = (0.8, 0.8, 0.8, 0.9)
VISITED: RGBA = (0.2, 0.55, 0.95, 1.0)
STAGE1: RGBA = (0.95, 0.6, 0.1, 1.0)
STAGE2: RGBA = (0.1, 0.7, 0.3, 1.0)
LINK: RGBA = (0.6, 0.2, 0.8, 0.6)
BLACK: RGBA = (0.0, 0.0, 0.0, 1.0)


def pose_topic(robot_id: int) -> str:
    return f"/robot_{robot_id}/pose"


class Mark(NamedTuple):
    """One visualization_msgs/Marker of the scene, by what the scene's markers differ in:
    every other field holds the message's default (added, unrotated, shown for ever)."""

    ns: str
    mid: int
    kind: int
    scale: float
    colour: RGBA
    at: tuple[float, float, float] = (0.0, 0.0, 0.0)
    points: Sequence[XY] = ()
    colours: Sequence[RGBA] = ()
    text: str = ""


def marker_array_bytes(step: int, marks: Sequence[Mark]) -> bytes:
    """The MarkerArray of `marks` stamped at `step`, as rclpy serializes it (up to the
    padding bytes): each marker one struct.pack of a layout made once per shape. rclpy took
    0.7 ms a step to serialize the scene's Marker objects (eleven nested messages each) at
    12 robots and 2 ms at 50, and wire_size.Writer, a call per field, as long; this, 0.18
    and 0.77 ms (office, unloaded). test_run_record pins the bytes against rclpy's."""
    out = [b"\x00\x01\x00\x00", struct.pack("<I", len(marks))]
    at = 4                                          # offset in the CDR body, mod 8
    frame = FRAME.encode() + b"\x00"
    for m in marks:
        ns, text = m.ns.encode() + b"\x00", m.text.encode() + b"\x00"
        layout, at_end = _marker_layout(at, len(ns), len(text), len(m.points), len(m.colours))
        out.append(layout.pack(
            step, 0, len(frame), frame, len(ns), ns, m.mid, m.kind, Marker.ADD,
            *m.at, 0.0, 0.0, 0.0, 1.0, m.scale, m.scale, m.scale, *m.colour,
            0, 0, False,                            # lifetime 0 (for ever), frame_locked
            len(m.points), *[v for x, y in m.points for v in (x, y, 0.0)],
            len(m.colours), *[v for c in m.colours for v in c],
            1, b"\x00",                              # texture_resource
            0, 0, 1, b"\x00", 1, b"\x00", 0,          # texture: an empty CompressedImage
            0,                                      # uv_coordinates
            len(text), text, 1, b"\x00",              # text, mesh_resource
            1, b"\x00", 0, False))                    # mesh_file: none; embedded materials
        at = at_end
    return b"".join(out)


@lru_cache(maxsize=1024)
def _marker_layout(at: int, ns: int, text: int, points: int, colours: int
                   ) -> tuple[struct.Struct, int]:
    """A Marker's CDR layout from body offset `at` (mod 8), its strings `ns` and `text`
    that many bytes long (with the NUL), with `points` Points and `colours` ColorRGBA; and
    the offset after it, mod 8. Fields align to their own size; strings and counts to 4."""
    fmt, o = ["<"], at

    def put(code: str, size: int, count: int = 1) -> None:
        nonlocal o
        if count == 0:
            return
        if -o % size:
            fmt.append(f"{-o % size}x")
            o += -o % size
        fmt.append(f"{count}{code}")
        o += size * count

    def string(n: int) -> None:
        nonlocal o
        put("I", 4)
        fmt.append(f"{n}s")
        o += n

    put("i", 4)
    put("I", 4)
    string(len(FRAME) + 1)                          # header: stamp, frame_id
    string(ns)
    put("i", 4, 3)                                  # id, type, action
    put("d", 8, 7 + 3)                              # pose (position, orientation), scale
    put("f", 4, 4)                                  # color
    put("i", 4)
    put("I", 4)                                     # lifetime
    put("?", 1)                                     # frame_locked
    put("I", 4)
    put("d", 8, 3 * points)                         # points: a count, then the items
    put("I", 4)
    put("f", 4, 4 * colours)                        # colors
    string(1)                                       # texture_resource
    put("i", 4)
    put("I", 4)
    string(1)                                       # texture: header's frame_id
    string(1)                                       # texture.format
    put("I", 4)                                     # texture.data
    put("I", 4)                                     # uv_coordinates
    string(text)
    string(1)                                       # mesh_resource
    string(1)                                       # mesh_file.filename
    put("I", 4)                                     # mesh_file.data
    put("?", 1)                                     # mesh_use_embedded_materials
    return struct.Struct("".join(fmt)), o % 8


def pose_bytes(step: int, x: float, y: float, yaw: float) -> bytes:
    """geometry_msgs/PoseStamped in the world frame, as rclpy serializes it."""
    w = wire_size.Writer()
    w.header(step, FRAME)
    w.put("7d", x, y, 0.0, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    return w.bytes()


def map_markers(world: World) -> bytes:
    """Region and obstacles: outlines as line strips, one marker per polygon."""
    wmap = world.wmap
    line = 0.04 * wmap.side
    marks = [Mark("region", 0, Marker.LINE_STRIP, line, BLACK,
                  points=list(wmap.boundary.exterior.coords))]
    marks += [Mark("obstacles", j, Marker.LINE_STRIP, line, GREY, points=list(o.exterior.coords))
              for j, o in enumerate(wmap.obstacles)]
    return marker_array_bytes(0, marks)


def step_markers(world: World, newly_visited: list[XY]) -> bytes:
    """The scene after the world's latest step (call after `advance`), serialized."""
    k, side = world.k, world.wmap.side
    marks: list[Mark] = []
    for i in world.robot_ids:
        lost = i not in world.live
        colour = GREY if lost else (STAGE2 if world.stages[i] == SEARCH else STAGE1)
        x, y = world.positions[i]
        marks.append(Mark("robots", i, Marker.SPHERE, 0.35 * side, colour, (x, y, 0.0)))
        marks.append(Mark("robot_ids", i, Marker.TEXT_VIEW_FACING, 0.4 * side, BLACK,
                          (x, y + 0.35 * side, 0.2 * side), text=str(i)))
    links: list[XY] = []
    for i in sorted(world.live):
        for n in world.neighbours_of(i):
            if n.id > i and n.bearing_valid:
                links += [world.positions[i], world.positions[n.id]]
    marks.append(Mark("radio", 0, Marker.LINE_LIST, 0.02 * side, LINK, points=links))
    if newly_visited:
        marks.append(Mark("visited", k, Marker.POINTS, 0.15 * side, VISITED,
                          points=newly_visited))
    if world.reference is not None and (k % KEYFRAME == 0 or world.done
                                        or world.consensus_steps == k):
        ref = world.reference
        labels = sorted(world.vertices)
        marks.append(Mark("vertices", 0, Marker.POINTS, 0.1 * side, LIGHT,
                          points=[ref.vertex(lb) for lb in labels],
                          colours=[VISITED if lb in world.visited else LIGHT for lb in labels]))
    return marker_array_bytes(k, marks)


def poses(world: World) -> dict[int, bytes]:
    """Each live robot's pose in the world frame (heading: its last move's direction),
    serialized."""
    out = {}
    for i in sorted(world.live):
        traj = world.trajectory[i]
        (x0, y0), (x1, y1) = traj[-2] if len(traj) > 1 else traj[-1], traj[-1]
        yaw = math.atan2(y1 - y0, x1 - x0) if (x1, y1) != (x0, y0) else 0.0
        out[i] = pose_bytes(world.k, x1, y1, yaw)
    return out


class SceneState:
    """What the scene carries from step to step in one run: the vertices already drawn as
    visited (`new` gives what a step adds, in world coordinates)."""

    def __init__(self) -> None:
        self._seen: set = set()

    def new(self, world: World) -> list[tuple[float, float]]:
        if world.reference is None:
            return []
        fresh = sorted(world.visited - self._seen)
        self._seen |= set(fresh)
        return [world.reference.vertex(lb) for lb in fresh]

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

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from trigrid_agent import convert, topics
from trigrid_agent.messages import SEARCH

from .world import World

FRAME = topics.WORLD_FRAME
SCENE = "/trigrid/scene"
SCENE_MAP = "/trigrid/scene/map"
KEYFRAME = 50

GREY = ColorRGBA(r=0.55, g=0.55, b=0.55, a=1.0)
LIGHT = ColorRGBA(r=0.8, g=0.8, b=0.8, a=0.9)
VISITED = ColorRGBA(r=0.2, g=0.55, b=0.95, a=1.0)
STAGE1 = ColorRGBA(r=0.95, g=0.6, b=0.1, a=1.0)
STAGE2 = ColorRGBA(r=0.1, g=0.7, b=0.3, a=1.0)
LINK = ColorRGBA(r=0.6, g=0.2, b=0.8, a=0.6)
BLACK = ColorRGBA(r=0.0, g=0.0, b=0.0, a=1.0)


def pose_topic(robot_id: int) -> str:
    return f"/robot_{robot_id}/pose"


def _header(step: int) -> Header:
    return convert.step_header(step, FRAME)


def _marker(step: int, ns: str, mid: int, kind: int, scale: float, colour: ColorRGBA,
            points: list[tuple[float, float]] | None = None) -> Marker:
    m = Marker(header=_header(step), ns=ns, id=mid, type=kind, action=Marker.ADD,
               pose=Pose(orientation=Quaternion(w=1.0)), scale=Vector3(x=scale, y=scale,
                                                                       z=scale),
               color=colour, lifetime=Duration(sec=0, nanosec=0), frame_locked=False)
    if points is not None:
        m.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in points]
    return m


def map_markers(world: World) -> MarkerArray:
    """Region and obstacles: outlines as line strips, one marker per polygon."""
    wmap = world.wmap
    side = wmap.side
    out = [_marker(0, "region", 0, Marker.LINE_STRIP, 0.04 * side, BLACK,
                   list(wmap.boundary.exterior.coords))]
    for j, o in enumerate(wmap.obstacles):
        out.append(_marker(0, "obstacles", j, Marker.LINE_STRIP, 0.04 * side, GREY,
                           list(o.exterior.coords)))
    return MarkerArray(markers=out)


def step_markers(world: World, newly_visited: list[tuple[float, float]],
                 cache: dict[tuple[str, int], Marker] | None = None) -> MarkerArray:
    """The scene after the world's latest step (call after `advance`).

    With a `cache` (one per run), each robot's sphere and label are built once and updated
    in place from then on: a message's constructor builds every nested default, which was
    most of the scene's cost. The caller serialises the array before the next step."""
    k, side = world.k, world.wmap.side
    cache = {} if cache is None else cache
    out: list[Marker] = []
    header = _header(k)
    for i in world.robot_ids:
        lost = i not in world.live
        colour = GREY if lost else (STAGE2 if world.stages[i] == SEARCH else STAGE1)
        x, y = world.positions[i]
        m = cache.get(("robots", i))
        if m is None:
            m = cache["robots", i] = _marker(k, "robots", i, Marker.SPHERE, 0.35 * side, colour)
        m.header, m.color = header, colour
        m.pose.position.x, m.pose.position.y = float(x), float(y)
        out.append(m)
        t = cache.get(("robot_ids", i))
        if t is None:
            t = cache["robot_ids", i] = _marker(k, "robot_ids", i, Marker.TEXT_VIEW_FACING,
                                                 0.4 * side, BLACK)
            t.text = str(i)
            t.pose.position.z = 0.2 * side
        t.header = header
        t.pose.position.x, t.pose.position.y = float(x), float(y) + 0.35 * side
        out.append(t)
    links: list[tuple[float, float]] = []
    for i in sorted(world.live):
        for n in world.neighbours_of(i):
            if n.id > i and n.bearing_valid:
                links += [world.positions[i], world.positions[n.id]]
    out.append(_marker(k, "radio", 0, Marker.LINE_LIST, 0.02 * side, LINK, links))
    if newly_visited:
        out.append(_marker(k, "visited", k, Marker.POINTS, 0.15 * side, VISITED,
                           newly_visited))
    if world.reference is not None and (k % KEYFRAME == 0 or world.done
                                        or world.consensus_steps == k):
        ref = world.reference
        labels = sorted(world.vertices)
        m = _marker(k, "vertices", 0, Marker.POINTS, 0.1 * side, LIGHT,
                    [ref.vertex(lb) for lb in labels])
        m.colors = [VISITED if lb in world.visited else LIGHT for lb in labels]
        out.append(m)
    return MarkerArray(markers=out)


def poses(world: World, cache: dict[int, PoseStamped] | None = None) -> dict[int, PoseStamped]:
    """Each live robot's pose in the world frame (heading: its last move's direction); with
    a `cache`, updated in place like step_markers' robots."""
    cache = {} if cache is None else cache
    out = {}
    header = _header(world.k)
    for i in sorted(world.live):
        traj = world.trajectory[i]
        (x0, y0), (x1, y1) = traj[-2] if len(traj) > 1 else traj[-1], traj[-1]
        yaw = math.atan2(y1 - y0, x1 - x0) if (x1, y1) != (x0, y0) else 0.0
        m = cache.get(i)
        if m is None:
            m = cache[i] = PoseStamped(pose=Pose(position=Point(), orientation=Quaternion()))
        m.header = header
        p, o = m.pose.position, m.pose.orientation
        p.x, p.y = float(x1), float(y1)
        o.z, o.w = math.sin(yaw / 2), math.cos(yaw / 2)
        out[i] = m
    return out


class SceneState:
    """What the scene carries from step to step in one run: the vertices already drawn as
    visited (`new` gives what a step adds, in world coordinates), and the robots' markers
    and poses that step_markers and poses update in place."""

    def __init__(self) -> None:
        self._seen: set = set()
        self.markers: dict[tuple[str, int], Marker] = {}
        self.poses: dict[int, PoseStamped] = {}

    def new(self, world: World) -> list[tuple[float, float]]:
        if world.reference is None:
            return []
        fresh = sorted(world.visited - self._seen)
        self._seen |= set(fresh)
        return [world.reference.vertex(lb) for lb in fresh]

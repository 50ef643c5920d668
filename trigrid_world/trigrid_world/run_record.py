"""What a run's bag holds: its topics, and the run-level messages both engines record.

The ROS world node records the bytes it actually sends and receives; the direct engine
records the same topics through `DirectRecorder`, so `inspect` and the pictures work on both.
"""

from __future__ import annotations

import json
from pathlib import Path

from geometry_msgs.msg import Point32, Polygon, PoseStamped
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from trigrid_agent import convert, topics, wire_size
from trigrid_agent.messages import Observation, RadioMessage, StepReply
from trigrid_msgs import msg as tm

from . import scene
from .live import LiveView
from .params import RunParams
from .recorder import BagRecorder
from .world import World


def type_name(mtype: type) -> str:
    return f"{mtype.__module__.split('.')[0]}/msg/{mtype.__name__}"


def run_topics(robot_ids: list[int], namespaces: dict[int, str] | None = None
               ) -> list[tuple[str, type, object]]:
    """(topic, type, QoS) of every topic of a run, world topics first; each robot's in its
    namespace (/robot_<i> unless `namespaces` says otherwise)."""
    ns = namespaces or {}
    q, latched = topics.STEP_QOS, topics.LATCHED_QOS
    out: list[tuple[str, type, object]] = [
        (topics.CLOCK, Clock, q),
        (topics.RUN_INFO, tm.RunInfo, latched),
        (topics.WORLD_STATE, tm.WorldState, q),
        (topics.SUMMARY, tm.RunSummary, latched),
    ]
    out += [(scene.SCENE_MAP, MarkerArray, latched), (scene.SCENE, MarkerArray, q)]
    for i in robot_ids:
        out += [
            (topics.observation(i, ns.get(i)), tm.Observation, q),
            (topics.outbox(i, ns.get(i)), tm.RadioBatch, q),
            (topics.state(i, ns.get(i)), tm.RobotState, q),
            (scene.pose_topic(i), PoseStamped, q),
        ]
    return out


def live_view(port: int, robot_ids: list[int], namespaces: dict[int, str] | None = None
              ) -> LiveView:
    """The live view of a run with these robots, on 127.0.0.1:port."""
    return LiveView(port, [(n, type_name(t)) for n, t, _ in run_topics(robot_ids, namespaces)])


def opening_messages(world: World, params: RunParams) -> list[tuple[str, object]]:
    """(topic, message) a run starts with, before its first step: its parameters and map."""
    return [(topics.RUN_INFO, run_info_msg(world, params)),
            (scene.SCENE_MAP, scene.map_markers(world))]


def step_messages(world: World, state: scene.SceneState) -> list[tuple[str, object]]:
    """(topic, message) of the world after its latest step: ground truth, then the viewer's
    scene, each as the CDR bytes rclpy would make of it (`serialized` takes those or a
    message)."""
    out: list[tuple[str, object]] = [
        (topics.WORLD_STATE, world_state_bytes(world)),
        (scene.SCENE, scene.step_markers(world, state.new(world)))]
    if world.k % scene.KEYFRAME == 0:   # the latched map again, for live viewers joining late
        out.append((scene.SCENE_MAP, scene.map_markers(world)))
    out += [(scene.pose_topic(i), p) for i, p in scene.poses(world).items()]
    return out


def header(step: int) -> Header:
    """World-frame contents, on the step clock."""
    return convert.step_header(step, topics.WORLD_FRAME)


def _polygon(poly) -> Polygon:
    return Polygon(points=[Point32(x=float(x), y=float(y), z=0.0)
                           for x, y in list(poly.exterior.coords)[:-1]])


def run_info_msg(world: World, params: RunParams) -> tm.RunInfo:
    wmap = world.wmap
    return tm.RunInfo(
        header=header(world.k),
        map_name=wmap.name,
        map_yaml=wmap.text,
        boundary=_polygon(wmap.boundary),
        obstacles=[_polygon(o) for o in wmap.obstacles],
        side=wmap.side,
        sensing_range=wmap.sensing_range,
        comm_range=wmap.comm_range,
        robots=params.robots,
        seed=params.seed,
        policy=params.policy,
        frames=params.frames,
        config_json=params.to_json(),
    )


def world_state_bytes(world: World) -> bytes:
    """trigrid_msgs/WorldState of the world after its latest step as rclpy serializes it (up
    to the padding bytes), written field by field: building and serializing the message (two
    Points per robot) took 420 us a step at 12 robots and 1.1 ms at 50 (office, unloaded),
    these bytes 115 us and 0.6 ms, half of it the snapshot. test_run_record pins it against
    rclpy's."""
    s = world.snapshot()
    w = wire_size.Writer()
    w.header(s.step, topics.WORLD_FRAME)
    w.put("I", s.step)
    w.seq("I", s.robot_ids)
    w.points(s.positions)
    w.seq("B", s.stages)
    w.seq("?", s.lost)
    w.seq("d", s.grid_theta)
    w.points(s.grid_q)
    w.put("2d", s.theta_spread, s.q_spread)
    w.seq("I", s.first_visits)
    w.seq("d", s.path_lengths)
    w.strings(s.events)
    w.put("2I", s.vertices, s.visited)
    w.put("d", s.coverage)
    w.points(s.targets)
    w.seq("q", s.target_found_step)
    w.seq("I", s.target_found_by)
    return w.bytes()


def serialized(msg: object) -> bytes:
    """A message's CDR bytes; bytes already serialized are themselves."""
    return msg if isinstance(msg, bytes) else serialize_message(msg)


def clock_msg(step: int) -> Clock:
    """The run's step clock as ROS sim time, so nodes with use_sim_time follow the run."""
    return Clock(clock=convert.step_header(step, "").stamp)


def summary_msg(summary: dict) -> tm.RunSummary:
    return tm.RunSummary(header=header(int(summary.get("steps") or 0)),
                         complete=bool(summary["complete"]),
                         summary_json=json.dumps(summary, indent=2, sort_keys=True))


class DirectRecorder:
    """Records a direct-engine run with the topics and messages of a ROS run."""

    def __init__(self, directory: Path, world: World, params: RunParams,
                 live: LiveView | None = None) -> None:
        self.bag = BagRecorder(directory)
        self.live = live
        self._k = 0
        for name, mtype, qos in run_topics(world.robot_ids):
            self.bag.add_topic(name, type_name(mtype), qos)
        for name, msg in opening_messages(world, params):
            self._write(name, msg)
        self._scene = scene.SceneState()
        # each outbox's messages as the world relays them over ROS (the bytes the outbox
        # held), by the step they were sent, until they are due in their receivers' inboxes
        self._delay = params.comm_delay
        self._sent: dict[int, dict[tuple[int, int, int], wire_size.Relayed]] = {}

    def _write(self, name: str, msg: object) -> None:
        data = serialized(msg)
        self.bag.write(name, data)
        if self.live is not None:
            self.live.log(name, data, self._k)

    def step(self, world: World, observations: dict[int, Observation],
             inboxes: dict[int, list[RadioMessage]], replies: dict[int, StepReply]) -> None:
        """One step: call after `world.advance(replies)`."""
        self._k = world.k
        self._write(topics.CLOCK, clock_msg(world.k - 1))
        # as the ROS path writes them, bytes without rclpy objects (wire_size): built as
        # messages, they took the recorder as long as the engine's step at 12 robots
        step = world.k - 1                 # the step the observations and replies are of
        # the world delivers a message 1 + comm_delay steps after it was sent, or never
        due = self._sent.pop(step - 1 - self._delay, {})
        for i in sorted(observations):
            radio = [due[m.sender, m.receiver, m.seq] for m in inboxes[i]]
            self._write(topics.observation(i), wire_size.encode_observation(
                observations[i], topics.odom_frame(i), radio))
        for i in sorted(replies):
            r = replies[i]
            batch = wire_size.encode_batch(r.status.step, i, r.outbox)
            self._write(topics.outbox(i), batch)
            self._write(topics.state(i), wire_size.encode_status(r.status))
            if r.outbox:
                self._sent.setdefault(r.status.step, {}).update(
                    ((m.sender, m.receiver, m.seq), m)
                    for m in wire_size.split_batch(batch).messages)
        for name, msg in step_messages(world, self._scene):
            self._write(name, msg)

    def close(self, summary: dict) -> None:
        self._write(topics.SUMMARY, summary_msg(summary))
        self.bag.close()

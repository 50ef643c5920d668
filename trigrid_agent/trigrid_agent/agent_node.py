"""The robot node: <namespace>/agent, a thin shell that moves messages in and out of Robot.

Its id comes from one place, the `robot_id` parameter; its namespace (/robot_<id> unless
`--ros-args -r __ns:=/scout_3` or the constructor says otherwise) only places its topics,
which are relative names (observation, radio/outbox, ...) and remap like any ROS name.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import fields

import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from trigrid_msgs import msg as tm

from . import executors, topics, wire_size
from .messages import RobotStatus
from .parameters import declare, declare_all
from .robot import Robot, RobotParams
from .signals import StopSignal
from .step_clock import follow_step_clock, set_step

IDENTITY = {"robot_id": (0, "this robot's id, 1..n (required)", 0, 200),
            "seed": (0, "the run's seed (the robot draws from seed and id)", 0, 2**62)}


UNMATCHED_AFTER = 15.0  # s without the world's readers before a robot says so


def lean_node_options() -> dict[str, object]:
    """Node options for a robot without parameter services, type-description service or
    /rosout writer: 4 DDS endpoints instead of 19. Every participant learns every other's
    endpoints, so at 50-100 processes these are most of what discovery carries; the robot
    still logs to its console (its log file) and reads its parameters as ever."""
    return {"start_parameter_services": False, "enable_rosout": False,
            "parameter_overrides": [Parameter("start_type_description_service", value=False)]}


class AgentNode(Node):
    def __init__(self, robot_id: int | None = None, *, context: Context | None = None,
                 namespace: str | None = None, services: bool = True,
                 **overrides: object) -> None:
        ns = namespace or (topics.namespace(robot_id) if robot_id is not None else None)
        super().__init__("agent", namespace=ns, context=context,
                         **({} if services else lean_node_options()))
        # the run's time is its step clock (step k = k s), read from each observation's stamp
        follow_step_clock(self)
        given = overrides | ({"robot_id": robot_id} if robot_id is not None else {})
        p = {name: declare(self, name, default, text, lo, hi, given.get(name))
             for name, (default, text, lo, hi) in IDENTITY.items()}
        p |= declare_all(self, RobotParams, overrides)
        rid = int(p["robot_id"])
        if rid < 1:
            raise ValueError("robot_id must be set to a positive integer (-p robot_id:=N)")
        self.robot = Robot(rid, RobotParams(**{f.name: p[f.name] for f in fields(RobotParams)}),
                           int(p["seed"]))
        self.robot_id = rid
        self.finished = False
        self.started = False  # got a first step from the world
        self._last_step = -1
        q = topics.STEP_QOS
        self._pub_out = self.create_publisher(tm.RadioBatch, topics.OUTBOX, q)
        self._pub_state = self.create_publisher(tm.RobotState, topics.STATE, q)
        # taken as bytes: read straight into the core's messages (wire_size)
        self._sub_obs = self.create_subscription(tm.Observation, topics.OBSERVATION,
                                                 self._on_obs, q, raw=True)
        # Announce readiness until the world starts the clock.
        # steady, not sim time: before the world's first /clock, sim time stands still
        self._ready_timer = self.create_timer(0.2, self._announce,
                                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._up_at = time.monotonic()
        self._said_unmatched = False
        self.get_logger().info(f"robot {self.robot_id} up; waiting for the world")
        self._announce()

    def _announce(self) -> None:
        # READY means: the world's readers of all our topics are matched, so no reply of ours
        # can be dropped for want of discovery (the world checks the other direction).
        pubs = (self._pub_out, self._pub_state)
        unmatched = [p.topic_name for p in pubs if p.get_subscription_count() < 1]
        if unmatched:
            if not self._said_unmatched and time.monotonic() - self._up_at > UNMATCHED_AFTER:
                # which way discovery failed, for a robot that never comes up in a big run
                self._said_unmatched = True
                self.get_logger().warning(f"no reader of {', '.join(unmatched)} after "
                                          f"{UNMATCHED_AFTER:.0f} s")
            return
        self._pub_state.publish(wire_size.encode_status(
            RobotStatus(0, self.robot_id, tm.RobotState.READY, False, 0.0, 0.0, 0.0, 0.0, 0.0,
                        policy=self.robot.params.policy)
        ))

    def _on_obs(self, data: bytes) -> None:
        """A step starts: the observation carries the robot's radio inbox too, so one
        message wakes the robot once a step."""
        obs, inbox, (sec, nanosec) = wire_size.read_observation(data)
        if obs.finished:
            self.finished = True
            return
        if obs.step <= self._last_step:
            return
        self.started = True
        set_step(self, TimeMsg(sec=sec, nanosec=nanosec))
        if self._ready_timer is not None:
            self._ready_timer.cancel()
            self.destroy_timer(self._ready_timer)
            self._ready_timer = None
        reply = self.robot.step(obs, inbox)
        self._last_step = obs.step
        # the outbox as its bytes: building its rclpy objects cost more than sending them
        self._pub_out.publish(wire_size.encode_batch(obs.step, self.robot_id, reply.outbox))
        self._pub_state.publish(wire_size.encode_status(reply.status))  # with the move


WORLD_GONE_S = 3.0      # no world on our topics for this long after the start: exit
WORLD_CHECK_S = 0.2     # how often to look for the world on our topics
STARTUP_TIMEOUT_S = 300.0


def hosted(args: list[str]) -> tuple[list[tuple[int, str]], bool]:
    """(robot id, namespace) of each robot this process hosts, from the arguments before
    --ros-args: `--robots 1,2,3 [--namespaces /a,/b,/c]`, [] for the usual one robot of the
    robot_id parameter; and whether its nodes offer parameter services
    (`--no-parameter-services`: see lean_node_options)."""
    ap = argparse.ArgumentParser(prog="agent_node", exit_on_error=False, allow_abbrev=False)
    ap.add_argument("--robots", help="several robots in this process: their ids, 1,2,3")
    ap.add_argument("--namespaces", help="their namespaces in the same order "
                    "(default /robot_<id>)")
    ap.add_argument("--no-parameter-services", action="store_true",
                    help="no parameter or type-description services and no /rosout writer")
    try:
        ns, rest = ap.parse_known_args(args)
    except argparse.ArgumentError as exc:
        raise ValueError(str(exc)) from None
    if rest:
        raise ValueError(f"unknown arguments {' '.join(rest)} (ROS arguments go after "
                         "--ros-args)")
    services = not ns.no_parameter_services
    if ns.robots is None:
        if ns.namespaces is not None:
            raise ValueError("--namespaces goes with --robots")
        return [], services
    try:
        ids = [int(x) for x in ns.robots.split(",")]
    except ValueError:
        raise ValueError(f"--robots {ns.robots!r}: robot ids, comma-separated (1,2,3)") from None
    names = (ns.namespaces.split(",") if ns.namespaces is not None
             else [topics.namespace(i) for i in ids])
    if len(names) != len(ids) or len(set(ids)) != len(ids) or min(ids) < 1:
        raise ValueError(f"--robots {ns.robots!r} --namespaces {ns.namespaces!r}: distinct "
                         "positive ids, one namespace each")
    return list(zip(ids, names, strict=True)), services


UNUSED_IMPORTS = ("rosidl_generator_py.generate_py_impl", "_hashlib")


def skip_unused_imports() -> None:
    """Keep two imports no robot uses out of this process: about 6 MiB of resident memory
    in each of a run's robot processes.

    The first publisher imports rosidl_generator_py for its import_type_support, and that
    package's __init__ also imports the code generator (rosidl_parser, lark); numpy.random
    imports secrets -> hmac -> _hashlib, which maps OpenSSL's libcrypto. Both imports are
    guarded by `except ImportError` (hashlib falls back to its built-in digests), and a None
    entry in sys.modules makes them raise one. A process that has loaded one keeps it.
    """
    for name in UNUSED_IMPORTS:
        sys.modules.setdefault(name, None)


def main(argv: list[str] | None = None) -> int:
    """One robot (the robot_id parameter), or with --robots several in one process: a team
    of 100 is then a handful of DDS participants, not a hundred (each participant discovers
    every other one), and they share one executor."""
    skip_unused_imports()
    argv = list(argv if argv is not None else sys.argv)
    stop = StopSignal()
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    nodes: list[AgentNode] = []
    try:
        robots, services = hosted(remove_ros_args(argv)[1:])
        if robots and any(a.startswith("robot_id:=") for a in argv):
            raise ValueError("--robots names the robots: no robot_id parameter with it")
        for rid, ns in robots:
            nodes.append(AgentNode(rid, namespace=ns, services=services))
            if nodes[-1].robot_id != rid:   # a robot_id parameter would name them all
                raise ValueError("--robots names the robots: no robot_id parameter with it")
        if not nodes:
            node = AgentNode(services=services)
            if node.get_namespace() == "/":
                # started without a namespace: its topics go under /robot_<id>, as the world
                # expects by default (a namespace given on the command line always wins)
                rid = node.robot_id
                node.destroy_node()
                node = AgentNode(namespace=topics.namespace(rid), services=services)
            nodes.append(node)
        return spin(nodes, stop)
    except (ValueError, ParameterException) as exc:   # bad input: one line, exit 2
        print(f"agent: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


def spin(nodes: list[AgentNode], stop: StopSignal) -> int:
    """Until every robot here is told the run is over (0), a signal (128 + its number), or
    the world is gone or never came (1)."""
    executor = executors.make()
    for node in nodes:
        executor.add_node(node)
    started = last_seen = checked = time.monotonic()
    while rclpy.ok() and not all(n.finished for n in nodes) and not stop:
        executor.spin_once(timeout_sec=0.2)
        now = time.monotonic()
        if now - checked < WORLD_CHECK_S:
            continue   # the graph query costs more than a step's work: not every message
        checked = now
        if any(n.count_publishers(n._sub_obs.topic_name) > 0 for n in nodes):
            last_seen = now
        elif any(n.started for n in nodes) and now - last_seen > WORLD_GONE_S:
            nodes[0].get_logger().error("the world is gone: stopping")
            return 1
        elif not any(n.started for n in nodes) and now - started > STARTUP_TIMEOUT_S:
            nodes[0].get_logger().error("no world came up: stopping")
            return 1
    return stop.exit_code if stop else 0


if __name__ == "__main__":
    sys.exit(main())

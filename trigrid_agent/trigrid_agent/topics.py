"""Topic layout and QoS shared by the world and the robots.

Robot i talks only in its namespace (/robot_i unless started under another): the world
publishes its observation, which carries its radio inbox (one message wakes the robot once a
step), and the robot publishes its radio outbox and its state, which carries its move (where
it goes, the grid to sense next). Nothing carries another robot's inbox, so a robot cannot
overhear the radio: the world is the only relay (issue 4, isolation).
"""

from __future__ import annotations

import re

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Lock-step traffic: every message matters, none is stale, and a step is small.
STEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
# Published once per run and wanted by late joiners (a recorder, a viewer).
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

CLOCK = "/clock"  # rosgraph_msgs/Clock: step k of the run is k seconds of sim time
WORLD_FRAME = "world"  # the world's ground truth
RUN_INFO = "/trigrid/run_info"
WORLD_STATE = "/trigrid/world_state"
SUMMARY = "/trigrid/summary"


def odom_frame(robot_id: int) -> str:
    """Robot i's private frame: where it woke up, a heading it never learns (Remark 3.1)."""
    return f"robot_{robot_id}/odom"


# A robot's topics, relative: the agent resolves them in its own namespace (/robot_<i> by
# default, whatever `--ros-args -r __ns:=...` says otherwise), and they remap like any name.
OBSERVATION = "observation"
OUTBOX = "radio/outbox"
STATE = "state"
_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def namespace(robot_id: int) -> str:
    """Robot i's default namespace."""
    return f"/robot_{robot_id}"


def check_namespace(ns: str) -> str:
    """A fully qualified ROS namespace (/a/b_2), or a ValueError saying what is wrong."""
    parts = ns.split("/")
    if not ns.startswith("/") or ns == "/" or not all(_TOKEN.fullmatch(p) for p in parts[1:]):
        raise ValueError(f"{ns!r} is not a namespace like /robot_3 or /team_a/scout_3: "
                         "a leading /, then letters, digits and _ (not first), separated by /")
    return ns


def check_namespaces(names: tuple[str, ...], robots: int, what: str) -> tuple[str, ...]:
    """One namespace per robot, in id order, each valid and none repeated; else a ValueError
    naming `what` (the option or parameter they came from)."""
    if len(names) != robots:
        raise ValueError(f"{what} names {len(names)} namespaces for {robots} robots: give one "
                         "per robot, in id order")
    try:
        for n in names:
            check_namespace(n)
    except ValueError as exc:
        raise ValueError(f"{what}: {exc}") from None
    if len(set(names)) != len(names):
        raise ValueError(f"{what} repeats a namespace: each robot needs its own")
    return names


def _full(name: str, robot_id: int, ns: str | None) -> str:
    return f"{ns or namespace(robot_id)}/{name}"


def observation(robot_id: int, ns: str | None = None) -> str:
    return _full(OBSERVATION, robot_id, ns)


def outbox(robot_id: int, ns: str | None = None) -> str:
    return _full(OUTBOX, robot_id, ns)


def state(robot_id: int, ns: str | None = None) -> str:
    return _full(STATE, robot_id, ns)

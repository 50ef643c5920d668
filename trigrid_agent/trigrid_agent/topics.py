"""Topic layout and QoS shared by the world and the robots.

Robot i talks only on /robot_i/...: the world publishes its observation and its radio inbox,
the robot publishes its move, its radio outbox and its state. Nothing carries another robot's
inbox, so a robot cannot overhear the radio: the world is the only relay (issue 4, isolation).
"""

from __future__ import annotations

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


def namespace(robot_id: int) -> str:
    return f"/robot_{robot_id}"


def observation(robot_id: int) -> str:
    return f"{namespace(robot_id)}/observation"


def inbox(robot_id: int) -> str:
    return f"{namespace(robot_id)}/radio/inbox"


def outbox(robot_id: int) -> str:
    return f"{namespace(robot_id)}/radio/outbox"


def move(robot_id: int) -> str:
    return f"{namespace(robot_id)}/move"


def state(robot_id: int) -> str:
    return f"{namespace(robot_id)}/state"

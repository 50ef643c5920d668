"""Sim time without a /clock subscription, for nodes that learn each step from a message.

A node with `use_sim_time` subscribes to /clock and takes one more message a step. A robot
already gets its observation, stamped on the step clock, at the start of every step, and the
world is the node that publishes /clock: both can set their clock themselves. With 12 robot
processes that second message a robot a step was about a sixth of a step's wall time
(office, 887 steps: 15.3 / 13.6 ms a step with it, 13.0 / 11.0 without). The node still runs
on sim time (`use_sim_time` is true, `get_clock().now()` is the step), and a tool that sets
`use_sim_time` again brings the subscription back, which then sets the same times.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time as TimeMsg
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time import Time
from rclpy.time_source import CLOCK_TOPIC


def follow_step_clock(node: Node) -> None:
    """Put `node` on sim time, fed by `set_step` instead of /clock."""
    node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    for sub in list(node.subscriptions):
        if sub.topic_name == CLOCK_TOPIC:
            node.destroy_subscription(sub)


def set_step(node: Node, stamp: TimeMsg) -> None:
    """The step clock has reached `stamp` (step k is k s)."""
    node.get_clock().set_ros_time_override(Time.from_msg(stamp))

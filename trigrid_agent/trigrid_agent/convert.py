"""Lossless conversion between the core's dataclasses and trigrid_msgs messages."""

from __future__ import annotations

from collections.abc import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point as PointMsg
from std_msgs.msg import Header

from trigrid_msgs import msg as tm

from . import topics
from .grid import Label
from .messages import (
    MapFragment,
    Observation,
    RadioMessage,
    RobotStatus,
    SensedVertex,
    ValueFragment,
)


def step_header(step: int, frame_id: str) -> Header:
    """A header on the step clock: step k is k s of the sim time /clock publishes."""
    return Header(stamp=Time(sec=int(step), nanosec=0), frame_id=frame_id)


def point(x: float, y: float) -> PointMsg:
    return PointMsg(x=float(x), y=float(y), z=0.0)


def grid_msg(theta: float, qx: float, qy: float) -> tm.Grid:
    return tm.Grid(theta=float(theta), q=point(qx, qy))


def observation_to_msg(o: Observation, radio: Sequence[tm.RadioMessage] = ()) -> tm.Observation:
    """Everything in it is in the robot's private frame, robot_<i>/odom; `radio` is the
    robot's inbox of the step, each message as its sender sent it (in the link frame)."""
    return tm.Observation(
        header=step_header(o.step, topics.odom_frame(o.robot_id)),
        step=o.step,
        robot_id=o.robot_id,
        position=point(o.x, o.y),
        moved=o.moved,
        neighbours=[
            tm.Neighbour(id=n.id, range=n.range, bearing=n.bearing, bearing_valid=n.bearing_valid)
            for n in o.neighbours
        ],
        sensed=_sensed_msg(o.sensed),
        finished=o.finished,
        targets=[point(x, y) for x, y in o.targets],
        radio=list(radio),
    )


def _sensed_msg(sensed: Sequence[SensedVertex]) -> tm.SensedVertices:
    return tm.SensedVertices(a=[s.a for s in sensed], b=[s.b for s in sensed],
                             free=[s.free for s in sensed],
                             reachable=[s.reachable for s in sensed])


def _labels(labels: Sequence[Label]) -> tuple[list[int], list[int]]:
    return [lb[0] for lb in labels], [lb[1] for lb in labels]


def _values_to_msg(f: ValueFragment) -> tm.ValueFragment:
    a, b = _labels(f.labels)
    return tm.ValueFragment(a=a, b=b, value=f.value)


def _values_from_msg(f: tm.ValueFragment) -> ValueFragment:
    return ValueFragment(tuple(zip(f.a, f.b, strict=True)), tuple(f.value))


def radio_to_msg(r: RadioMessage) -> tm.RadioMessage:
    a, b = _labels(r.map.labels)
    return tm.RadioMessage(
        sender=r.sender,
        receiver=r.receiver,
        seq=r.seq,
        ack=r.ack,
        stage=r.stage,
        grid_origin=r.origin,
        theta=r.theta,
        q=point(r.qx, r.qy),
        map=tm.MapFragment(a=a, b=b, state=r.map.state),
        has_target=r.target is not None,
        target_a=r.target[0] if r.target is not None else 0,
        target_b=r.target[1] if r.target is not None else 0,
        visits=_values_to_msg(r.visits),
        edges=_values_to_msg(r.edges),
        finds=_values_to_msg(r.finds),
    )


def radio_from_msg(m: tm.RadioMessage) -> RadioMessage:
    return RadioMessage(
        sender=m.sender,
        receiver=m.receiver,
        seq=m.seq,
        ack=m.ack,
        stage=m.stage,
        origin=m.grid_origin,
        theta=m.theta,
        qx=m.q.x,
        qy=m.q.y,
        map=MapFragment(tuple(zip(m.map.a, m.map.b, strict=True)), tuple(m.map.state)),
        target=(m.target_a, m.target_b) if m.has_target else None,
        visits=_values_from_msg(m.visits),
        edges=_values_from_msg(m.edges),
        finds=_values_from_msg(m.finds),
    )


def batch_to_msg(step: int, robot_id: int, messages: list[RadioMessage]) -> tm.RadioBatch:
    return tm.RadioBatch(
        step=step, robot_id=robot_id, messages=[radio_to_msg(r) for r in messages]
    )


def batch_from_msg(m: tm.RadioBatch) -> list[RadioMessage]:
    return radio_from_msgs(m.messages)


def radio_from_msgs(messages: Sequence[tm.RadioMessage]) -> list[RadioMessage]:
    return [radio_from_msg(r) for r in messages]


def status_to_msg(s: RobotStatus) -> tm.RobotState:
    return tm.RobotState(
        step=s.step,
        robot_id=s.robot_id,
        stage=s.stage,
        stopped=s.stopped,
        grid=grid_msg(s.theta, s.qx, s.qy),
        position=point(s.x, s.y),
        known_vertices=s.known,
        visited_vertices=s.visited,
        open_vertices=s.open,
        grid_origin=s.origin,
        policy=s.policy,
        targets_known=s.targets_known,
    )


def status_from_msg(m: tm.RobotState) -> RobotStatus:
    return RobotStatus(
        step=m.step,
        robot_id=m.robot_id,
        stage=m.stage,
        stopped=m.stopped,
        theta=m.grid.theta,
        qx=m.grid.q.x,
        qy=m.grid.q.y,
        x=m.position.x,
        y=m.position.y,
        known=m.known_vertices,
        visited=m.visited_vertices,
        open=m.open_vertices,
        origin=m.grid_origin,
        policy=m.policy,
        targets_known=m.targets_known,
    )

"""Every core <-> ROS message conversion is lossless, through the serializer too, and the core's
constants are the .msg files' constants."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

import trigrid_msgs.msg as tm
from trigrid_agent import convert, messages, wire_size
from trigrid_agent.messages import (
    MapFragment,
    MoveCommand,
    Neighbour,
    Observation,
    RadioMessage,
    RobotStatus,
    SensedVertex,
    ValueFragment,
)

u32 = st.integers(0, 2**32 - 1)
f64 = st.floats(allow_nan=False, allow_infinity=False, width=64)
states = st.sampled_from([messages.BLOCKED, messages.OPEN, messages.VISITED])
stages = st.sampled_from([messages.CONSENSUS, messages.SEARCH])
i32 = st.integers(-2**31, 2**31 - 1)

neighbour = st.builds(Neighbour, u32, f64, f64, st.booleans())
sensed = st.builds(SensedVertex, i32, i32, st.booleans(), st.booleans())
points = st.lists(st.tuples(f64, f64), max_size=3).map(tuple)
observation = st.builds(Observation, u32, u32, f64, f64, st.booleans(),
                        st.lists(neighbour, max_size=4).map(tuple),
                        st.lists(sensed, max_size=6).map(tuple), st.booleans(), points)
label = st.tuples(i32, i32)


def labelled(kind, values, most: int):
    """A fragment: n labels and n values."""
    return st.integers(0, most).flatmap(lambda n: st.builds(
        kind, st.lists(label, min_size=n, max_size=n).map(tuple),
        st.lists(values, min_size=n, max_size=n).map(tuple)))


radio = st.builds(RadioMessage, u32, u32, u32, st.integers(-1, 2**40), stages, u32, f64, f64,
                  f64, labelled(MapFragment, states, 5), st.none() | label,
                  labelled(ValueFragment, u32, 4), labelled(ValueFragment, u32, 4),
                  labelled(ValueFragment, st.just(1), 3))
status = st.builds(RobotStatus, u32, u32, stages, st.booleans(), f64, f64, f64, f64, f64, u32,
                   u32, u32, u32, st.sampled_from(["paper", "split", ""]), u32)


def through_the_wire(msg):
    """What a subscriber gets: the message serialized and deserialized as DDS would."""
    return deserialize_message(serialize_message(msg), type(msg))


@settings(max_examples=150, deadline=None)
@given(observation)
def test_observation_round_trip(o):
    """The robot reads its observation from the bytes (wire_size), not through rclpy."""
    msg = convert.observation_to_msg(o)
    stamp = (through_the_wire(msg).header.stamp.sec, msg.header.stamp.nanosec)
    assert wire_size.read_observation(serialize_message(msg)) == (o, [], stamp)


@settings(max_examples=150, deadline=None)
@given(radio)
def test_radio_message_round_trip(r):
    assert convert.radio_from_msg(through_the_wire(convert.radio_to_msg(r))) == r


@settings(max_examples=60, deadline=None)
@given(u32, u32, st.lists(radio, max_size=4))
def test_radio_batch_round_trip(step, robot_id, batch):
    msg = through_the_wire(convert.batch_to_msg(step, robot_id, batch))
    assert (msg.step, msg.robot_id) == (step, robot_id)
    assert convert.batch_from_msg(msg) == batch


@settings(max_examples=60, deadline=None)
@given(observation, st.lists(radio, max_size=4))
def test_an_observation_carries_the_robots_inbox(o, inbox):
    msg = convert.observation_to_msg(o, [convert.radio_to_msg(r) for r in inbox])
    assert convert.radio_from_msgs(through_the_wire(msg).radio) == inbox
    stamp = (through_the_wire(msg).header.stamp.sec, msg.header.stamp.nanosec)
    assert wire_size.read_observation(serialize_message(msg)) == (o, inbox, stamp)


@settings(max_examples=150, deadline=None)
@given(status)
def test_a_state_on_the_wire_carries_the_robots_move(s):
    """The world moves a robot by its state: where it goes, the grid it senses next."""
    got = convert.status_from_msg(through_the_wire(convert.status_to_msg(s))).move
    assert got == s.move == MoveCommand(s.step, s.robot_id, s.x, s.y, s.theta, s.qx, s.qy)


@settings(max_examples=150, deadline=None)
@given(status)
def test_robot_status_round_trip(s):
    assert convert.status_from_msg(through_the_wire(convert.status_to_msg(s))) == s


def test_the_core_constants_are_the_msg_constants():
    assert (messages.BLOCKED, messages.OPEN, messages.VISITED) == (
        tm.MapFragment.BLOCKED, tm.MapFragment.OPEN, tm.MapFragment.VISITED)
    assert (messages.CONSENSUS, messages.SEARCH) == (tm.RobotState.CONSENSUS,
                                                     tm.RobotState.SEARCH)
    assert messages.BLOCKED < messages.OPEN < messages.VISITED   # merging takes the maximum

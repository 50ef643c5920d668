"""What the world records: its ground truth written as bytes is what rclpy would write."""

import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trigrid_world import engine
from trigrid_world.params import RunParams


def _world_state_msg(world):
    """The world's WorldState built as rclpy's message, the long way: the reference."""
    from trigrid_agent import convert, topics
    from trigrid_msgs import msg as tm

    s = world.snapshot()
    return tm.WorldState(
        header=convert.step_header(s.step, topics.WORLD_FRAME), step=s.step,
        robot_ids=list(s.robot_ids), positions=[convert.point(x, y) for x, y in s.positions],
        stages=bytes(s.stages), lost=list(s.lost), grid_theta=list(s.grid_theta),
        grid_q=[convert.point(x, y) for x, y in s.grid_q], theta_spread=s.theta_spread,
        q_spread=s.q_spread, first_visits=list(s.first_visits),
        path_lengths=list(s.path_lengths), events=list(s.events), vertices=s.vertices,
        visited=s.visited, coverage=s.coverage,
        targets=[convert.point(x, y) for x, y in s.targets],
        target_found_step=list(s.target_found_step), target_found_by=list(s.target_found_by))


@pytest.mark.parametrize("params,lose", [
    (RunParams(map="paper_like", robots=5, seed=1, policy="paper", max_steps=120), False),
    (RunParams(map="office", robots=4, seed=2, policy="split", targets=3), True),
    (RunParams(map="corridors", robots=1, seed=0, policy="nearest"), False),
], ids=["paper", "targets-lost", "one-robot"])
def test_the_ground_truth_as_bytes_is_what_rclpy_serializes(params, lose):
    """Every step of a run (stage 1 with no T^ yet, stage 2, targets found, a robot lost and
    back, its events): the bytes decode to the reference message, and are as long as
    rclpy's (whose padding bytes are whatever its buffer held, so not compared)."""
    from rclpy.serialization import deserialize_message, serialize_message

    from trigrid_msgs import msg as tm
    from trigrid_world.run_record import world_state_bytes

    world, robots = engine.build(params)
    seen = {"events": 0, "lost": 0, "targets": 0, "vertices": 0}
    while not world.done:
        engine.step(world, robots)
        if lose and world.k == 30:
            world.mark_lost(2)
        if lose and world.k == 60:
            world.rejoin(2)
        data, msg = world_state_bytes(world), _world_state_msg(world)
        assert deserialize_message(data, tm.WorldState) == msg, world.k
        assert len(data) == len(serialize_message(msg)), world.k
        seen["events"] += bool(msg.events)
        seen["lost"] += any(msg.lost)
        seen["targets"] += any(f >= 0 for f in msg.target_found_step)
        seen["vertices"] += msg.vertices > 0
    assert seen["vertices"]
    if lose:
        assert seen["events"] and seen["lost"] and seen["targets"], seen


def test_a_field_that_does_not_fit_is_refused():
    from trigrid_agent.wire_size import Writer

    with pytest.raises(struct.error):
        Writer().put("I", -1)


def _as_marker(step, m):
    """A scene Mark as rclpy's Marker, built the long way: the reference for its bytes."""
    from builtin_interfaces.msg import Duration, Time
    from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
    from std_msgs.msg import ColorRGBA, Header
    from visualization_msgs.msg import Marker

    def colour(c):
        return ColorRGBA(r=c[0], g=c[1], b=c[2], a=c[3])

    return Marker(header=Header(stamp=Time(sec=step, nanosec=0), frame_id="world"), ns=m.ns,
                  id=m.mid, type=m.kind, action=Marker.ADD,
                  pose=Pose(position=Point(x=m.at[0], y=m.at[1], z=m.at[2]),
                            orientation=Quaternion(w=1.0)),
                  scale=Vector3(x=m.scale, y=m.scale, z=m.scale), color=colour(m.colour),
                  lifetime=Duration(sec=0, nanosec=0), frame_locked=False,
                  points=[Point(x=float(x), y=float(y), z=0.0) for x, y in m.points],
                  colors=[colour(c) for c in m.colours], text=m.text)


def _ros_text(max_size):
    """ROS strings: UTF-8 (no lone surrogates) without NUL (rclpy keeps a string only up
    to its first NUL)."""
    return st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
                   max_size=max_size)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**31 - 1), st.lists(st.tuples(
    _ros_text(max_size=8), st.integers(-2**31, 2**31 - 1), st.sampled_from([0, 2, 4, 5, 8, 9]),
    st.floats(0, 10), st.tuples(*[st.floats(0, 1)] * 4),
    st.tuples(*[st.floats(-1e6, 1e6)] * 3),
    st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6)), max_size=5),
    st.lists(st.tuples(*[st.floats(0, 1)] * 4), max_size=3), _ros_text(max_size=6)),
    max_size=4))
def test_the_scene_as_bytes_is_what_rclpy_serializes(step, marks):
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import MarkerArray

    from trigrid_world.scene import Mark, marker_array_bytes

    marks = [Mark(*m) for m in marks]
    want = MarkerArray(markers=[_as_marker(step, m) for m in marks])
    data = marker_array_bytes(step, marks)
    ref = serialize_message(want)
    assert len(data) == len(ref)
    assert deserialize_message(data, MarkerArray) == deserialize_message(ref, MarkerArray)


@given(st.integers(0, 2**31 - 1), st.floats(-1e6, 1e6), st.floats(-1e6, 1e6),
       st.floats(-math.pi, math.pi))
def test_a_pose_as_bytes_is_what_rclpy_serializes(step, x, y, yaw):
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Header

    from trigrid_world.scene import pose_bytes

    want = PoseStamped(header=Header(stamp=Time(sec=step, nanosec=0), frame_id="world"),
                       pose=Pose(position=Point(x=x, y=y, z=0.0),
                                 orientation=Quaternion(z=math.sin(yaw / 2),
                                                        w=math.cos(yaw / 2))))
    assert deserialize_message(pose_bytes(step, x, y, yaw), PoseStamped) == want


def test_a_direct_bag_holds_what_rclpy_makes_of_each_step(tmp_path, monkeypatch):
    """The direct engine's recorder writes every observation (with its radio inbox), outbox
    and state as bytes: each decodes to the message convert builds of the same step."""
    from rclpy.serialization import deserialize_message

    from trigrid_agent import convert, topics
    from trigrid_msgs import msg as tm
    from trigrid_world.run_record import DirectRecorder

    params = RunParams(map="corridors", robots=5, seed=4, policy="split", message_loss=0.2,
                       comm_delay=1, targets=2, max_steps=80)
    world, robots = engine.build(params)
    rec = DirectRecorder(tmp_path / "bag", world, params)
    written: dict[str, object] = {}
    monkeypatch.setattr(rec, "_write", written.__setitem__)
    heard = 0
    while not world.done:
        ex = engine.step(world, robots)
        rec.step(world, ex.observations, ex.inboxes, ex.replies)
        for i, obs in ex.observations.items():
            r = ex.replies[i]
            want = convert.observation_to_msg(obs, [convert.radio_to_msg(m)
                                                    for m in ex.inboxes[i]])
            assert deserialize_message(written[topics.observation(i)], tm.Observation) == want
            assert deserialize_message(written[topics.outbox(i)], tm.RadioBatch) == \
                convert.batch_to_msg(r.status.step, i, list(r.outbox))
            assert deserialize_message(written[topics.state(i)], tm.RobotState) == \
                convert.status_to_msg(r.status)
            heard += bool(ex.inboxes[i])
        assert len(rec._sent) <= 1 + params.comm_delay   # sent, and not due yet: no more
    assert heard > 50

"""The radio budget: wire_size gives exactly the bytes rclpy's serializer puts on the wire."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from trigrid_agent import convert, topics, wire_size
from trigrid_agent.messages import (
    MapFragment,
    Neighbour,
    Observation,
    RadioMessage,
    RobotStatus,
    SensedVertex,
    ValueFragment,
)


def labels(rng: np.random.Generator, n: int) -> tuple[tuple[int, int], ...]:
    return tuple((int(a), int(b)) for a, b in rng.integers(-2**31, 2**31, (n, 2)))


def random_message(rng: np.random.Generator, entries: int, target: bool) -> RadioMessage:
    states = tuple(int(v) for v in rng.integers(1, 4, entries))
    visits, edges, finds = (int(rng.choice([0, 0, 1, 5, 40])) for _ in range(3))
    return RadioMessage(
        sender=int(rng.integers(1, 200)), receiver=int(rng.integers(1, 200)),
        seq=int(rng.integers(0, 2**32)), ack=int(rng.integers(-1, 2**40)),
        stage=int(rng.integers(1, 3)), origin=int(rng.integers(0, 200)),
        theta=float(rng.uniform(-4, 4)), qx=float(rng.normal()), qy=float(rng.normal()),
        map=MapFragment(labels(rng, entries), states),
        target=labels(rng, 1)[0] if target else None,
        visits=ValueFragment(labels(rng, visits),
                             tuple(int(v) for v in rng.integers(0, 2**32, visits))),
        edges=ValueFragment(labels(rng, edges), tuple(int(v) for v in rng.integers(1, 65, edges))),
        finds=ValueFragment(labels(rng, finds), (1,) * finds),
    )


def wire(step: int, robot: int, msgs: list[RadioMessage]) -> bytes:
    return serialize_message(convert.batch_to_msg(step, robot, msgs))


@pytest.mark.parametrize("seed", range(40))
def test_batch_size_is_the_serialized_size(seed):
    rng = np.random.default_rng(seed)
    for _ in range(25):
        n = int(rng.integers(0, 7))
        msgs = [random_message(rng, int(rng.choice([0, 0, 1, 2, 3, 17, 200])),
                               bool(rng.integers(2))) for _ in range(n)]
        data = wire(int(rng.integers(0, 2**31)), int(rng.integers(1, 200)), msgs)
        total, map_bytes = wire_size.batch_sizes(msgs)
        assert wire_size.batch_size(msgs) == total == len(data)
        bare = [RadioMessage(**{**m.__dict__, "map": MapFragment()}) for m in msgs]
        assert map_bytes == len(data) - len(wire(0, 1, bare))
        assert wire_size.raw_map_bytes(data) == map_bytes
        assert (map_bytes > 0) == any(len(m.map) for m in msgs)


def test_raw_map_bytes_refuses_what_is_not_a_batch():
    with pytest.raises(ValueError):
        wire_size.raw_map_bytes(b"\x00\x01\x00\x00")
    data = wire(3, 1, [random_message(np.random.default_rng(0), 3, True)])
    with pytest.raises(ValueError):
        wire_size.raw_map_bytes(data + b"\x00" * 8)


def test_a_fragment_whose_columns_disagree_is_refused():
    """Labels and states are parallel arrays: a batch where they differ in length is not a
    fragment, for the byte count and for the conversion alike."""
    msg = convert.batch_to_msg(3, 1, [random_message(np.random.default_rng(1), 2, False)])
    msg.messages[0].map.b = [7]
    data = serialize_message(msg)
    with pytest.raises(ValueError, match="columns differ"):
        wire_size.raw_map_bytes(data)
    with pytest.raises(ValueError):
        convert.batch_from_msg(msg)


@pytest.mark.parametrize("seed", range(20))
def test_a_relayed_message_reaches_its_receiver_as_sent(seed):
    """The world hands each message on as the bytes its sender's outbox carried: spliced
    into an observation at whatever offset, it decodes to what rclpy would have sent."""
    from rclpy.serialization import deserialize_message

    from trigrid_msgs import msg as tm

    rng = np.random.default_rng(100 + seed)
    for _ in range(10):
        msgs = [random_message(rng, int(rng.choice([0, 1, 2, 3, 17])), bool(rng.integers(2)))
                for _ in range(int(rng.integers(0, 6)))]
        step, robot = int(rng.integers(0, 2**31)), int(rng.integers(1, 200))
        data = wire(step, robot, msgs)
        batch = wire_size.split_batch(data)
        assert (batch.step, batch.robot_id, batch.size) == (step, robot, len(data))
        assert batch.map_bytes == wire_size.raw_map_bytes(data)
        assert [(r.sender, r.receiver, r.seq) for r in batch.messages] == [
            (m.sender, m.receiver, m.seq) for m in msgs]
        # observations of every length before the radio: each message lands at both phases
        k = int(rng.integers(0, 4))
        obs = Observation(
            step, robot, float(rng.normal()), float(rng.normal()), bool(rng.integers(2)),
            tuple(Neighbour(j, 1.0, 0.5, True) for j in range(int(rng.integers(0, 3)))),
            tuple(SensedVertex(j, -j, bool(j % 2), True) for j in range(int(rng.integers(0, 5)))),
            targets=tuple((0.5 * j, 1.0) for j in range(k)))
        spliced = wire_size.encode_observation(obs, topics.odom_frame(robot), batch.messages)
        sent = convert.observation_to_msg(obs, [convert.radio_to_msg(m) for m in msgs])
        assert len(spliced) == len(serialize_message(sent))
        assert deserialize_message(spliced, tm.Observation) == sent


@pytest.mark.parametrize("seed", range(20))
def test_an_observation_encoded_by_hand_is_what_rclpy_encodes(seed):
    """Every field at every offset: frame names of each length modulo 8, and neighbours and
    targets after fields of each length."""
    from rclpy.serialization import deserialize_message

    from trigrid_msgs import msg as tm

    rng = np.random.default_rng(400 + seed)
    for _ in range(10):
        obs = random_observation(rng)
        frame = "f" * int(rng.integers(0, 12))
        data = wire_size.encode_observation(obs, frame)
        sent = convert.observation_to_msg(obs)
        sent.header.frame_id = frame
        assert len(data) == len(serialize_message(sent))
        assert deserialize_message(data, tm.Observation) == sent
    with pytest.raises(ValueError):
        wire_size.encode_observation(Observation(1, 1, 0.0, 0.0, False, (Neighbour(-1, 1.0, 0.0),)),
                                     "f")


def random_observation(rng: np.random.Generator) -> Observation:
    return Observation(
        int(rng.integers(0, 2**31)), int(rng.integers(1, 200)), float(rng.normal()),
        float(rng.normal()), bool(rng.integers(2)),
        tuple(Neighbour(j, float(rng.uniform(0, 3)), float(rng.normal()), bool(j % 3))
              for j in range(int(rng.integers(0, 4)))),
        tuple(SensedVertex(int(rng.integers(-99, 99)), -j, bool(j % 2), bool(j % 3))
              for j in range(int(rng.integers(0, 7)))),
        finished=bool(rng.integers(2)),
        targets=tuple((0.5 * j, 1.0) for j in range(int(rng.integers(0, 3)))))


def random_status(rng: np.random.Generator) -> RobotStatus:
    u32 = lambda: int(rng.integers(0, 2**32))
    return RobotStatus(u32(), u32(), int(rng.integers(0, 3)), bool(rng.integers(2)),
                       float(rng.normal()), float(rng.normal()), float(rng.normal()),
                       float(rng.normal()), float(rng.normal()), u32(), u32(), u32(), u32(),
                       "p" * int(rng.integers(0, 12)), u32())


@pytest.mark.parametrize("seed", range(20))
def test_a_state_on_the_wire_is_what_rclpy_makes_of_it(seed):
    from rclpy.serialization import deserialize_message

    from trigrid_msgs import msg as tm

    rng = np.random.default_rng(500 + seed)
    for _ in range(10):
        s = random_status(rng)
        data = wire_size.encode_status(s)
        assert len(data) == len(serialize_message(convert.status_to_msg(s)))
        assert deserialize_message(data, tm.RobotState) == convert.status_to_msg(s)
        assert wire_size.read_status(serialize_message(convert.status_to_msg(s))) == s
    nul = 4 + 92 + 4 + len(s.policy)        # the policy string's terminating byte
    for bad in (data[:-2], data + bytes(4), data[:nul] + b"x" + data[nul + 1:]):
        with pytest.raises(ValueError):   # cut short, too long, a policy with no end
            wire_size.read_status(bad)
    with pytest.raises(ValueError):
        wire_size.encode_status(RobotStatus(-1, 1, 1, False, 0.0, 0.0, 0.0, 0.0, 0.0))


def test_a_relayed_batch_must_be_whole():
    data = wire(3, 1, [random_message(np.random.default_rng(0), 3, True)])
    with pytest.raises(ValueError):
        wire_size.split_batch(data[:-4])


@pytest.mark.parametrize("seed", range(20))
def test_an_outbox_encoded_by_hand_is_what_rclpy_encodes(seed):
    from rclpy.serialization import deserialize_message

    from trigrid_msgs import msg as tm

    rng = np.random.default_rng(200 + seed)
    for _ in range(10):
        msgs = [random_message(rng, int(rng.choice([0, 1, 2, 3, 5, 17])), bool(rng.integers(2)))
                for _ in range(int(rng.integers(0, 6)))]
        step, robot = int(rng.integers(0, 2**31)), int(rng.integers(1, 200))
        data = wire_size.encode_batch(step, robot, msgs)
        assert len(data) == len(wire(step, robot, msgs)) == wire_size.batch_size(msgs)
        assert deserialize_message(data, tm.RadioBatch) == convert.batch_to_msg(step, robot, msgs)
        assert wire_size.raw_map_bytes(data) == wire_size.batch_sizes(msgs)[1]
    bad = random_message(rng, 1, False)
    with pytest.raises(ValueError):
        wire_size.encode_batch(1, 1, [RadioMessage(**{**bad.__dict__, "sender": -1})])


@pytest.mark.parametrize("seed", range(20))
def test_a_robot_reads_its_observation_as_rclpy_would(seed):
    from rclpy.serialization import deserialize_message

    from trigrid_msgs import msg as tm

    rng = np.random.default_rng(300 + seed)
    for _ in range(10):
        msgs = [random_message(rng, int(rng.choice([0, 1, 2, 3, 17])), bool(rng.integers(2)))
                for _ in range(int(rng.integers(0, 6)))]
        obs = random_observation(rng)
        sent = convert.observation_to_msg(obs, [convert.radio_to_msg(m) for m in msgs])
        assert wire_size.read_observation(serialize_message(sent)) == (obs, msgs, (obs.step, 0))
        assert convert.radio_from_msgs(deserialize_message(serialize_message(sent),
                                                           tm.Observation).radio) == msgs
    with pytest.raises(ValueError):
        wire_size.read_observation(serialize_message(sent)[:-2])
    with pytest.raises(ValueError):
        wire_size.read_observation(serialize_message(sent) + b"\x00" * 4)

"""A step's messages as CDR bytes, without rclpy: the exact size of a robot's outbox (a
trigrid_msgs/RadioBatch), its messages handed on to their receivers unopened, and the
observations and states that the world and the robots exchange every step.

The radio budget is counted by the pure world model, which both engines share, so it cannot
call rclpy's serializer. This mirrors the layout rclpy's CDR serializer gives RadioBatch
(a 4-byte encapsulation header, then little-endian XCDR1 with each field aligned to its own
size, counted from the end of the header), so the direct engine and the ROS path report the
same bytes; trigrid_agent/test/test_wire_size.py pins every function here against
rclpy.serialization.

`raw_map_bytes` reads the same layout from a serialized batch, so `inspect` can say how much
of a recording's radio traffic was map fragments without decoding every message.

`split_batch` and `encode_observation` let the world node relay a message as the bytes its
sender sent: decoding a RadioMessage into rclpy objects (a MapFragment and three
ValueFragments, each built twice) and encoding it again into the receiver's Observation was
the larger part of the world's work at 50 robots. A RadioMessage's layout depends on where it
starts only through the padding before `ack`, the one 8-aligned field that does not follow
another. `encode_batch`, `read_observation`, `encode_status` and `read_status` do the same for
the rest of a step: with many robots in range, rclpy's objects (a Neighbour per robot heard)
cost more to build and read than the bytes."""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

from .messages import (
    MapFragment,
    Neighbour,
    Observation,
    RadioMessage,
    RobotStatus,
    SensedVertex,
    ValueFragment,
)

ENCAPSULATION = 4      # CDR header: representation id and options
_POINT = 24            # geometry_msgs/Point: three float64
# a fragment is parallel sequences (int32 a, int32 b, then the values); one column's item size
_MAP = (4, 4, 1)       # MapFragment: a, b, uint8 state
_VALUE = (4, 4, 4)     # ValueFragment: a, b, uint32 value


def _align(offset: int, size: int) -> int:
    return offset + (-offset % size)


def _to_map(offset: int) -> int:
    """From the start of a RadioMessage to the start of its map."""
    o = _align(offset, 4) + 12           # sender, receiver, seq: uint32
    o = _align(o, 8) + 8                 # ack: int64
    o += 1                               # stage: uint8
    o = _align(o, 4) + 4                 # grid_origin: uint32
    o = _align(o, 8) + 8                 # theta: float64
    return _align(o, 8) + _POINT         # q


def _fragment(offset: int, count: int, columns: tuple[int, ...]) -> int:
    """A fragment of `count` vertices: each column a sequence (4-byte length, then items)."""
    o = offset
    for size in columns:
        o = _align(_align(o, 4) + 4, size) + size * count
    return o


def _after_map(offset: int) -> int:
    """From the end of the map to the start of visits: the declared target."""
    o = offset + 1                       # has_target: bool
    return _align(o, 4) + 8              # target_a, target_b: int32 (always on the wire)


def _message_end(offset: int, entries: int, *tail: int) -> int:
    """From the start of a RadioMessage to its end; `tail` counts visits, edges and finds.

    Every field aligns to at most 8 bytes, so a message's length depends on its offset only
    modulo 8: one computation per phase and counts, however many messages share them."""
    phase = offset % 8
    return offset - phase + _span_end(phase, entries, *tail)


@lru_cache(maxsize=4096)
def _span_end(offset: int, entries: int, *tail: int) -> int:
    o = _after_map(_fragment(_to_map(offset), entries, _MAP))
    for count in tail:
        o = _fragment(o, count, _VALUE)
    return o


Counts = tuple[int, int, int, int]  # map entries, visits, edges, finds of one message


def _batch_end(counts: Sequence[Counts]) -> int:
    o = 12                               # step, robot_id, messages: sequence length
    for c in counts:
        o = _message_end(o, *c)
    return o


def _counts(messages: Sequence[RadioMessage]) -> list[Counts]:
    # the fragments' columns, not len() of the fragment: a __len__ in Python per field
    return [(len(m.map.state), len(m.visits.value), len(m.edges.value), len(m.finds.value))
            for m in messages]


def batch_size(messages: Sequence[RadioMessage]) -> int:
    """len(serialize_message(batch_to_msg(step, robot_id, messages))), for any step and id."""
    return ENCAPSULATION + _batch_end(_counts(messages))


def batch_sizes(messages: Sequence[RadioMessage]) -> tuple[int, int]:
    """(bytes of the batch, of them the bytes its map fragments add to it)."""
    if not messages:
        return ENCAPSULATION + 12, 0     # most robots send nothing most steps
    counts = _counts(messages)
    total = _batch_end(counts)
    bare = total if not any(c[0] for c in counts) else _batch_end([(0, *c[1:]) for c in counts])
    return ENCAPSULATION + total, total - bare


_EMPTY = struct.Struct("<3I")          # an empty fragment: its three columns' lengths, all 0


def _count_at(body: memoryview, offset: int) -> int:
    """The length of the sequence whose length field is the next 4-aligned word."""
    (n,) = struct.unpack_from("<I", body, _align(offset, 4))
    return n


def _read_fragment(body: memoryview, offset: int, columns: tuple[int, int, int]
                   ) -> tuple[int, int]:
    """(vertices, end) of the fragment at `offset`; its columns must agree on the count."""
    offset = _align(offset, 4)
    if not any(_EMPTY.unpack_from(body, offset)):   # most are (visits, edges, finds)
        return 0, offset + 12
    n = _count_at(body, offset)
    for i, size in enumerate(columns):
        if i and _count_at(body, offset) != n:
            raise ValueError("a fragment's columns differ in length")
        offset = _fragment(offset, n, (size,))
    return n, offset


def _walk(data: bytes) -> tuple[memoryview, int, int, list[tuple[int, int, Counts]]]:
    """A serialized RadioBatch's body, step, robot id, and each message's (start, end,
    counts), checked against the layout: a ValueError if the bytes are not such a batch."""
    if len(data) < ENCAPSULATION + 12 or data[1] != 1:
        raise ValueError("not a little-endian CDR RadioBatch")
    body = memoryview(data)[ENCAPSULATION:]
    step, robot_id, count = struct.unpack_from("<3I", body, 0)
    spans = []
    o = 12
    try:
        for _ in range(count):
            start = _align(o, 4)
            n, o = _read_fragment(body, _to_map(start), _MAP)
            o = _after_map(o)
            tail = []
            for _ in range(3):
                k, o = _read_fragment(body, o, _VALUE)
                tail.append(k)
            spans.append((start, o, (n, *tail)))
    except struct.error as e:
        raise ValueError(f"a RadioBatch cut short: {e}") from None
    if o != len(body):
        raise ValueError(f"a RadioBatch of {count} messages is {o} bytes, not {len(body)}")
    return body, step, robot_id, spans


def _walked_map_bytes(body: memoryview, spans: list[tuple[int, int, Counts]]) -> int:
    """The bytes the map fragments add to a walked batch: its length less the same without."""
    counts = [c for _, _, c in spans]
    return len(body) - _batch_end([(0, *c[1:]) for c in counts]) if any(
        c[0] for c in counts) else 0


def raw_map_bytes(data: bytes) -> int:
    """The bytes map fragments add to one serialized RadioBatch (see `batch_sizes`)."""
    body, _, _, spans = _walk(data)
    return _walked_map_bytes(body, spans)


_PAD = bytes(4)
_HEAD = struct.Struct("<3I")           # a RadioMessage's sender, receiver, seq


@dataclass(frozen=True, slots=True)
class Relayed:
    """One RadioMessage as its sender's outbox carried it: whom it is from and for, the
    sender's step, and its bytes, which the relay hands on without decoding them."""

    sender: int
    receiver: int
    seq: int
    head: bytes   # sender, receiver, seq
    tail: bytes   # from ack on, as laid out from an 8-aligned offset

    def at(self, offset: int) -> bytes:
        """Its bytes at `offset` (4-aligned) of a CDR body: ack is 8-aligned, so four bytes of
        padding follow the head when the head starts 8-aligned; nothing else moves."""
        return self.head + _PAD + self.tail if offset % 8 == 0 else self.head + self.tail


class Batch(NamedTuple):
    step: int
    robot_id: int
    messages: tuple[Relayed, ...]
    size: int        # bytes of the serialized batch: what the radio budget counts
    map_bytes: int   # of them, what its map fragments add


def split_batch(data: bytes) -> Batch:
    """A serialized RadioBatch as its messages, unopened; a ValueError if it is not one."""
    body, step, robot_id, spans = _walk(data)
    messages = []
    for start, end, _ in spans:
        sender, receiver, seq = _HEAD.unpack_from(body, start)
        messages.append(Relayed(sender, receiver, seq, bytes(body[start:start + 12]),
                                bytes(body[_align(start + 12, 8):end])))
    return Batch(step, robot_id, tuple(messages), len(data), _walked_map_bytes(body, spans))


_MIDDLE = struct.Struct("<qB3xId3d")   # ack, stage, grid_origin, theta, q: from 8-aligned


def _pad(out: bytearray, size: int) -> None:
    """Align the next field to `size` bytes of the CDR body (which starts 4 bytes in)."""
    out += bytes(-(len(out) - ENCAPSULATION) % size)


class Writer:
    """CDR bytes as rclpy's serializer lays them out, field by field, for messages the world
    records every step (its ground truth, each robot's pose): a Point per robot, built and
    serialized by rclpy, cost more than the bytes. A sequence's items are aligned only when
    there are some, as rclpy does."""

    def __init__(self) -> None:
        self.out = bytearray(b"\x00\x01\x00\x00")

    def put(self, code: str, *values: float) -> None:
        """Values of one struct code of a single type (its size aligns them)."""
        _pad(self.out, struct.calcsize("<" + code[-1]))
        self.out += struct.pack("<" + code, *values)

    def seq(self, code: str, values: Sequence[float]) -> None:
        self.put("I", len(values))
        if values:
            self.put(f"{len(values)}{code}", *values)

    def string(self, text: str) -> None:
        b = text.encode() + b"\x00"
        self.put("I", len(b))
        self.out += b

    def strings(self, texts: Sequence[str]) -> None:
        self.put("I", len(texts))
        for t in texts:
            self.string(t)

    def header(self, step: int, frame_id: str) -> None:
        """std_msgs/Header on the step clock (convert.step_header)."""
        self.put("iI", step, 0)
        self.string(frame_id)

    def points(self, points: Sequence[tuple[float, float]]) -> None:
        """geometry_msgs/Point[] of plane points (z = 0)."""
        self.put("I", len(points))
        for x, y in points:
            self.put("3d", x, y, 0.0)

    def bytes(self) -> bytes:
        return bytes(self.out)


def _column(out: bytearray, code: str, values: Sequence[int]) -> None:
    _pad(out, 4)
    out += struct.pack(f"<I{len(values)}{code}", len(values), *values)


def _fragment_into(out: bytearray, labels: Sequence[tuple[int, int]], values: Sequence[int],
                   code: str) -> None:
    _column(out, "i", [lb[0] for lb in labels])
    _column(out, "i", [lb[1] for lb in labels])
    _column(out, code, values)


def encode_batch(step: int, robot_id: int, messages: Sequence[RadioMessage]) -> bytes:
    """A robot's outbox as rclpy would serialize `convert.batch_to_msg(step, robot_id,
    messages)` (up to the padding bytes' values), without building its rclpy objects: a
    RadioMessage's MapFragment and three ValueFragments cost more to build than to send."""
    out = bytearray(b"\x00\x01\x00\x00")
    try:
        out += _HEAD.pack(step, robot_id, len(messages))
        for m in messages:
            out += _HEAD.pack(m.sender, m.receiver, m.seq)
            _pad(out, 8)
            out += _MIDDLE.pack(m.ack, m.stage, m.origin, m.theta, m.qx, m.qy, 0.0)
            _fragment_into(out, m.map.labels, m.map.state, "B")
            t = m.target
            out.append(t is not None)                    # has_target: a byte where it falls
            _pad(out, 4)
            out += struct.pack("<ii", *(t if t is not None else (0, 0)))
            for f in (m.visits, m.edges, m.finds):
                _fragment_into(out, f.labels, f.value, "I")
    except struct.error as e:
        raise ValueError(f"a radio message that does not fit its fields: {e}") from None
    return bytes(out)


def _read_column(body: memoryview, o: int, code: str, size: int) -> tuple[tuple[int, ...], int]:
    o = _align(o, 4)
    (n,) = struct.unpack_from("<I", body, o)
    return struct.unpack_from(f"<{n}{code}", body, o + 4), o + 4 + size * n


def _read_labelled(body: memoryview, o: int, code: str, size: int
                   ) -> tuple[tuple[tuple[int, int], ...], tuple[int, ...], int]:
    o = _align(o, 4)
    if not any(_EMPTY.unpack_from(body, o)):   # most are (visits, edges, finds)
        return (), (), o + 12
    a, o = _read_column(body, o, "i", 4)
    b, o = _read_column(body, o, "i", 4)
    values, o = _read_column(body, o, code, size)
    if not len(a) == len(b) == len(values):
        raise ValueError("a fragment's columns differ in length")
    return tuple(zip(a, b, strict=True)), values, o


def _decode_message(body: memoryview, o: int) -> tuple[RadioMessage, int]:
    sender, receiver, seq = _HEAD.unpack_from(body, o)
    o = _align(o + 12, 8)
    ack, stage, origin, theta, qx, qy, _ = _MIDDLE.unpack_from(body, o)
    labels, state, o = _read_labelled(body, o + _MIDDLE.size, "B", 1)
    has_target = body[o]
    o = _align(o + 1, 4)
    target = struct.unpack_from("<ii", body, o) if has_target else None
    o += 8
    fragments = []
    for _ in range(3):
        lbs, values, o = _read_labelled(body, o, "I", 4)
        fragments.append(ValueFragment(lbs, values))
    return RadioMessage(sender, receiver, seq, ack, stage, origin, theta, qx, qy,
                        MapFragment(labels, state), target, *fragments), o


# a Neighbour (id, range, bearing, bearing_valid) by where its id falls modulo 8
_NEIGHBOUR = {0: struct.Struct("<I4x2d?"), 4: struct.Struct("<I2d?")}
_STAMP = struct.Struct("<iI")          # builtin_interfaces/Time: sec, nanosec


class Received(NamedTuple):
    observation: Observation
    inbox: list[RadioMessage]
    stamp: tuple[int, int]   # the header's stamp (sec, nanosec): the step clock


def read_observation(data: bytes) -> Received:
    """A serialized Observation as the core's Observation, its radio inbox and its header's
    stamp: the inverse of `encode_observation` (and of `convert.observation_to_msg`, through
    rclpy's serializer), without building rclpy objects (with 50 robots in range, its
    Neighbours and the inbox were a large part of a robot's step). A ValueError if it is not
    an Observation."""
    if len(data) < ENCAPSULATION + 8 or data[1] != 1:
        raise ValueError("not a little-endian CDR Observation")
    body = memoryview(data)[ENCAPSULATION:]
    try:
        stamp = _STAMP.unpack_from(body, 0)
        (n,) = struct.unpack_from("<I", body, 8)          # header: stamp, then frame_id
        o = _align(12 + n, 4)
        step, robot_id = struct.unpack_from("<2I", body, o)
        o = _align(o + 8, 8)
        x, y, _z, moved = struct.unpack_from("<3d?", body, o)
        o += 25
        o = _align(o, 4)
        (n,) = struct.unpack_from("<I", body, o)
        o += 4
        neighbours = []
        for _ in range(n):
            o = _align(o, 4)
            layout = _NEIGHBOUR[o % 8]
            neighbours.append(Neighbour(*layout.unpack_from(body, o)))
            o += layout.size
        a, o = _read_column(body, o, "i", 4)
        b, o = _read_column(body, o, "i", 4)
        free, o = _read_column(body, o, "?", 1)
        reachable, o = _read_column(body, o, "?", 1)
        if not len(a) == len(b) == len(free) == len(reachable):
            raise ValueError("the sensed vertices' columns differ in length")
        (finished,) = struct.unpack_from("<?", body, o)
        o = _align(o + 1, 4)
        (n,) = struct.unpack_from("<I", body, o)
        o += 4
        targets = []
        for _ in range(n):
            o = _align(o, 8)
            targets.append(struct.unpack_from("<2d", body, o))
            o += 24
        o = _align(o, 4)
        (n,) = struct.unpack_from("<I", body, o)
        o, inbox = o + 4, []
        for _ in range(n):
            m, o = _decode_message(body, _align(o, 4))
            inbox.append(m)
    except struct.error as e:
        raise ValueError(f"an Observation cut short: {e}") from None
    if o != len(body):
        raise ValueError(f"an Observation of {o} bytes, not {len(body)}")
    sensed = tuple(map(SensedVertex, a, b, free, reachable))
    obs = Observation(step, robot_id, x, y, moved, tuple(neighbours), sensed, finished,
                      tuple(targets))
    return Received(obs, inbox, stamp)


def encode_observation(o: Observation, frame_id: str, radio: Sequence[Relayed] = ()
                       ) -> bytes:
    """What rclpy would serialize of `convert.observation_to_msg(o, radio)` with `frame_id`
    in its header (up to the padding bytes' values, which CDR leaves unspecified), each radio
    message the bytes its sender sent (`Relayed`), without building rclpy objects: a robot
    with 50 in range hears a Neighbour each, and the world builds every robot's observation
    every step."""
    out = bytearray(b"\x00\x01\x00\x00")
    name = frame_id.encode() + b"\x00"
    try:
        out += struct.pack("<iII", o.step, 0, len(name))   # header: stamp, frame_id
        out += name
        _pad(out, 4)
        out += struct.pack("<2I", o.step, o.robot_id)
        _pad(out, 8)
        out += struct.pack("<3d?", o.x, o.y, 0.0, o.moved)
        _pad(out, 4)
        out += struct.pack("<I", len(o.neighbours))
        for n in o.neighbours:
            _pad(out, 4)
            out += _NEIGHBOUR[(len(out) - ENCAPSULATION) % 8].pack(
                n.id, n.range, n.bearing, n.bearing_valid)
        sensed = o.sensed
        _column(out, "i", [s.a for s in sensed])
        _column(out, "i", [s.b for s in sensed])
        _column(out, "?", [s.free for s in sensed])
        _column(out, "?", [s.reachable for s in sensed])
        out.append(bool(o.finished))
        _pad(out, 4)
        out += struct.pack("<I", len(o.targets))
        for x, y in o.targets:
            _pad(out, 8)
            out += struct.pack("<3d", x, y, 0.0)
        _pad(out, 4)
        out += struct.pack("<I", len(radio))
    except struct.error as e:
        raise ValueError(f"an observation that does not fit its fields: {e}") from None
    o_ = len(out) - ENCAPSULATION
    for m in radio:
        b = m.at(o_)
        out += b
        o_ += len(b)
    return bytes(out)


# RobotState up to its policy string: step, robot_id, stage, grid_origin, stopped, the grid
# (theta, q), the position, known, visited and open vertices (the body starts 8-aligned)
_STATE = struct.Struct("<2IB3xI?7xd3d3d3I")


def encode_status(s: RobotStatus) -> bytes:
    """What rclpy would serialize of `convert.status_to_msg(s)` (up to the padding bytes): a
    robot sends one a step, and the world takes one from every robot."""
    name = s.policy.encode() + b"\x00"
    try:
        out = bytearray(b"\x00\x01\x00\x00")
        out += _STATE.pack(s.step, s.robot_id, s.stage, s.origin, s.stopped, s.theta, s.qx,
                           s.qy, 0.0, s.x, s.y, 0.0, s.known, s.visited, s.open)
        out += struct.pack("<I", len(name)) + name
        _pad(out, 4)
        out += struct.pack("<I", s.targets_known)
    except struct.error as e:
        raise ValueError(f"a state that does not fit its fields: {e}") from None
    return bytes(out)


def read_status(data: bytes) -> RobotStatus:
    """`convert.status_from_msg(deserialize_message(data, RobotState))` without rclpy's
    objects; a ValueError if it is not a RobotState."""
    if len(data) < ENCAPSULATION + _STATE.size + 8 or data[1] != 1:
        raise ValueError("not a little-endian CDR RobotState")
    body = memoryview(data)[ENCAPSULATION:]
    try:
        (step, robot_id, stage, origin, stopped, theta, qx, qy, _, x, y, _, known, visited,
         open_) = _STATE.unpack_from(body, 0)
        o = _STATE.size
        (n,) = struct.unpack_from("<I", body, o)
        if n < 1 or body[o + 3 + n] != 0:
            raise ValueError("a RobotState whose policy is no string")
        policy = bytes(body[o + 4:o + 3 + n]).decode()
        o = _align(o + 4 + n, 4)
        (targets_known,) = struct.unpack_from("<I", body, o)
    except (struct.error, IndexError, UnicodeDecodeError) as e:
        raise ValueError(f"a RobotState cut short: {e}") from None
    if o + 4 != len(body):
        raise ValueError(f"a RobotState of {o + 4} bytes, not {len(body)}")
    return RobotStatus(step, robot_id, stage, stopped, theta, qx, qy, x, y, known, visited,
                       open_, origin, policy, targets_known)

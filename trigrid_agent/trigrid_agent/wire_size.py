"""The exact size on the wire of a robot's outbox, a trigrid_msgs/RadioBatch, without rclpy.

The radio budget is counted by the pure world model, which both engines share, so it cannot
call rclpy's serializer. This mirrors the layout rclpy's CDR serializer gives RadioBatch
(a 4-byte encapsulation header, then little-endian XCDR1 with each field aligned to its own
size, counted from the end of the header), so the direct engine and the ROS path report the
same bytes; trigrid_agent/test/test_wire_size.py pins it against
rclpy.serialization.serialize_message.

`raw_map_bytes` reads the same layout from a serialized batch, so `inspect` can say how much
of a recording's radio traffic was map fragments without decoding every message.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from .messages import RadioMessage

ENCAPSULATION = 4      # CDR header: representation id and options
_POINT = 24            # geometry_msgs/Point: three float64
_ENTRY = 17            # MapEntry: float64 x, float64 y, uint8 state
_VALUE = 20            # VertexValue: float64 x, float64 y, uint32 value
_TAIL = (_VALUE, _VALUE, _POINT)  # the sequences after the target: visits, edges, finds


def _align(offset: int, size: int) -> int:
    return offset + (-offset % size)


def _to_map(offset: int) -> int:
    """From the start of a RadioMessage to the end of its map's length field."""
    o = _align(offset, 4) + 12           # sender, receiver, seq: uint32
    o = _align(o, 8) + 8                 # ack: int64
    o += 1                               # stage: uint8
    o = _align(o, 4) + 4                 # grid_origin: uint32
    o = _align(o, 8) + 8                 # theta: float64
    o = _align(o, 8) + _POINT            # q
    return _align(o, 4) + 4              # map: sequence length


def _sequence(offset: int, count: int, size: int) -> int:
    """A sequence of `count` 8-aligned structs of `size` bytes after its length field: all
    but the last are padded to the next 8-aligned one."""
    if not count:
        return offset
    return _align(offset, 8) + _align(size, 8) * (count - 1) + size


def _after_entries(offset: int, entries: int) -> int:
    """From the end of the map's length field to the end of the target."""
    o = _sequence(offset, entries, _ENTRY) + 1   # has_target: bool
    return _align(o, 8) + _POINT         # target: always on the wire, zero when undeclared


def _after_map(offset: int, entries: int, *tail: int) -> int:
    """From the end of the map's length field to the end of the message; `tail` counts the
    _TAIL sequences' items."""
    o = _after_entries(offset, entries)
    for count, size in zip(tail, _TAIL, strict=True):
        o = _sequence(_align(o, 4) + 4, count, size)   # each after its length field
    return o


Counts = tuple[int, int, int, int]  # map entries, visits, edges, finds of one message


def _batch_end(counts: Sequence[Counts]) -> int:
    o = 12                               # step, robot_id, messages: sequence length
    for c in counts:
        o = _after_map(_to_map(o), *c)
    return o


def _counts(messages: Sequence[RadioMessage]) -> list[Counts]:
    return [(len(m.map), len(m.visits), len(m.edges), len(m.finds)) for m in messages]


def batch_size(messages: Sequence[RadioMessage]) -> int:
    """len(serialize_message(batch_to_msg(step, robot_id, messages))), for any step and id."""
    return ENCAPSULATION + _batch_end(_counts(messages))


def batch_sizes(messages: Sequence[RadioMessage]) -> tuple[int, int]:
    """(bytes of the batch, of them the bytes its map fragments add to it)."""
    counts = _counts(messages)
    total = _batch_end(counts)
    bare = total if not any(c[0] for c in counts) else _batch_end([(0, *c[1:]) for c in counts])
    return ENCAPSULATION + total, total - bare


def raw_map_bytes(data: bytes) -> int:
    """The bytes map fragments add to one serialized RadioBatch (see `batch_sizes`)."""
    if len(data) < ENCAPSULATION + 12 or data[1] != 1:
        raise ValueError("not a little-endian CDR RadioBatch")
    body = memoryview(data)[ENCAPSULATION:]
    (count,) = struct.unpack_from("<I", body, 8)
    counts: list[Counts] = []
    o = 12
    for _ in range(count):
        o = _to_map(o)
        (n,) = struct.unpack_from("<I", body, o - 4)
        o = _after_entries(o, n)
        tail = []
        for size in _TAIL:
            o = _align(o, 4)
            (k,) = struct.unpack_from("<I", body, o)
            o = _sequence(o + 4, k, size)
            tail.append(k)
        counts.append((n, *tail))
    if o != len(body):
        raise ValueError(f"a RadioBatch of {count} messages is {o} bytes, not {len(body)}")
    return o - _batch_end([(0, *c[1:]) for c in counts])

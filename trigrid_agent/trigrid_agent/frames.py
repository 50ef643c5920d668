"""Rigid 2-D frames and the link frame of Remark 3.1.

Robots share no coordinate frame. Robot i sends robot j its values re-expressed in the link
frame F_ij: origin at p_j, x axis along the line from p_i to p_j. The sender builds F_ij from
its range and bearing to j; the receiver undoes it from its bearing to i. Both sides use the
geometry of the same instant, so the round trip is exact up to rounding.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from .grid import Point


@dataclass(frozen=True)
class Frame:
    """A private frame: world = R(rotation) * local + origin."""

    rotation: float
    ox: float
    oy: float

    @functools.cached_property
    def _cs(self) -> tuple[float, float, float, float]:
        """cos and sin of the rotation and of its inverse, once per frame."""
        return (math.cos(self.rotation), math.sin(self.rotation),
                math.cos(-self.rotation), math.sin(-self.rotation))

    def to_world(self, p: Point) -> Point:
        c, s, _, _ = self._cs
        x, y = p
        return (c * x - s * y + self.ox, s * x + c * y + self.oy)

    def from_world(self, p: Point) -> Point:
        _, _, c, s = self._cs
        x, y = p[0] - self.ox, p[1] - self.oy
        return (c * x - s * y, s * x + c * y)

    def angle_to_world(self, a: float) -> float:
        return a + self.rotation

    def angle_from_world(self, a: float) -> float:
        return a - self.rotation


class Link:
    """Geometry of one radio link as one end measures it, in that end's own frame.

    A robot builds one per neighbour and step and uses each for one message each way, so what
    both directions need is worked out once, here (a cached_property took a lock per link)."""

    __slots__ = ("own", "range", "bearing", "peer", "_out", "_back")

    def __init__(self, own: Point, range: float, bearing: float) -> None:
        self.own, self.range, self.bearing = own, range, bearing
        # the other robot's position in our frame: the link frame's origin
        self.peer = (own[0] + range * math.cos(bearing), own[1] + range * math.sin(bearing))
        out, back = -bearing, bearing + math.pi   # the sender's turn, the receiver's
        self._out = (math.cos(out), math.sin(out))
        self._back = (math.cos(back), math.sin(back))

    def __repr__(self) -> str:
        return f"Link(own={self.own!r}, range={self.range!r}, bearing={self.bearing!r})"

    # Sender side: own frame -> F_(self, other); origin at the other robot.
    def encode_point(self, x: float, y: float) -> Point:
        c, s = self._out
        px, py = self.peer
        dx, dy = x - px, y - py
        return (c * dx - s * dy, s * dx + c * dy)

    def encode_angle(self, a: float) -> float:
        return a - self.bearing

    # Receiver side: F_(other, self) -> own frame; the x axis points from the other robot to us.
    def decode_point(self, x: float, y: float) -> Point:
        c, s = self._back
        return (c * x - s * y + self.own[0], s * x + c * y + self.own[1])

    def decode_angle(self, a: float) -> float:
        return a + self.bearing + math.pi

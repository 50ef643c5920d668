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


@dataclass(frozen=True)
class Link:
    """Geometry of one radio link as one end measures it, in that end's own frame."""

    own: Point        # the measuring robot's own position
    range: float      # distance to the other robot
    bearing: float    # direction to the other robot

    @functools.cached_property
    def _other(self) -> Point:
        """The other robot's position in our frame: the link frame's origin."""
        return (self.own[0] + self.range * math.cos(self.bearing),
                self.own[1] + self.range * math.sin(self.bearing))

    @functools.cached_property
    def _turns(self) -> tuple[float, float, float, float]:
        """cos and sin of the sender's turn (-bearing) and the receiver's (bearing + pi)."""
        out, back = -self.bearing, self.bearing + math.pi
        return math.cos(out), math.sin(out), math.cos(back), math.sin(back)

    # Sender side: own frame -> F_(self, other); origin at the other robot.
    def encode_point(self, x: float, y: float) -> Point:
        px, py = self._other
        c, s, _, _ = self._turns
        dx, dy = x - px, y - py
        return (c * dx - s * dy, s * dx + c * dy)

    def encode_angle(self, a: float) -> float:
        return a - self.bearing

    # Receiver side: F_(other, self) -> own frame; the x axis points from the other robot to us.
    def decode_point(self, x: float, y: float) -> Point:
        _, _, c, s = self._turns
        return (c * x - s * y + self.own[0], s * x + c * y + self.own[1])

    def decode_angle(self, a: float) -> float:
        return a + self.bearing + math.pi

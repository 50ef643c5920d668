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

import numpy as np

from .grid import Point


def _rotate(x: np.ndarray, y: np.ndarray, angle: float) -> tuple[np.ndarray, np.ndarray]:
    c, s = math.cos(angle), math.sin(angle)
    return c * x - s * y, s * x + c * y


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

    # Sender side: own frame -> F_(self, other); origin at the other robot.
    def encode_points(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        px = self.own[0] + self.range * math.cos(self.bearing)
        py = self.own[1] + self.range * math.sin(self.bearing)
        return _rotate(np.asarray(x, float) - px, np.asarray(y, float) - py, -self.bearing)

    def encode_angle(self, a: float) -> float:
        return a - self.bearing

    # Receiver side: F_(other, self) -> own frame; the x axis points from the other robot to us.
    def decode_points(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rx, ry = _rotate(np.asarray(x, float), np.asarray(y, float), self.bearing + math.pi)
        return rx + self.own[0], ry + self.own[1]

    def decode_angle(self, a: float) -> float:
        return a + self.bearing + math.pi

"""Triangular grid geometry T[q, theta] with side r (paper, Sec. 3).

A vertex is q + a*r*n1(theta) + b*r*n2(theta) for integers (a, b); (a, b) is its stable label.
The grid is 60-degree symmetric, so headings are compared and averaged on 6*theta.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

Label = tuple[int, int]
Point = tuple[float, float]

SIXTY = math.pi / 3.0
# The six neighbours of a vertex in label space: +-n1, +-n2, +-(n2 - n1).
NEIGHBOUR_OFFSETS: tuple[Label, ...] = ((1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1))
_OFFSET_SET = frozenset(NEIGHBOUR_OFFSETS)  # membership by hash, not six comparisons


def wrap_pi(angle: float) -> float:
    """Angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def heading_difference(a: float, b: float) -> float:
    """Smallest rotation (radians, >= 0) taking heading a's grid lines onto heading b's."""
    return abs(wrap_pi(6.0 * (a - b))) / 6.0


def normalise_heading(theta: float) -> float:
    """The representative of a grid heading in [0, 60 degrees)."""
    return theta % SIXTY


def mean_heading(thetas: Iterable[float]) -> float:
    """Average of grid headings that respects the grid's 60-degree symmetry.

    The paper averages theta directly (eq. 1), which is only meaningful for headings far from
    the wrap-around; the mean of unit vectors at 6*theta is the symmetric equivalent.
    """
    t = np.fromiter(thetas, dtype=float)
    if t.size == 0:
        raise ValueError("mean_heading of no headings")
    s = float(np.sin(6.0 * t).sum())
    c = float(np.cos(6.0 * t).sum())
    if abs(s) < 1e-15 and abs(c) < 1e-15:
        return normalise_heading(float(t[0]))  # cancelling headings: keep the first (own) one
    return normalise_heading(math.atan2(s, c) / 6.0)


@dataclass(frozen=True)
class Grid:
    """The triangular grid through vertex q with heading theta and side length `side`."""

    theta: float
    qx: float
    qy: float
    side: float

    @property
    def q(self) -> Point:
        return (self.qx, self.qy)

    @functools.cached_property
    def _basis(self) -> tuple[float, float, float, float]:
        """Computed once per grid: every vertex and label goes through it."""
        r = self.side
        return (
            r * math.cos(self.theta),
            r * math.sin(self.theta),
            r * math.cos(self.theta + SIXTY),
            r * math.sin(self.theta + SIXTY),
        )

    def vertex(self, label: Label) -> Point:
        ax, ay, bx, by = self._basis
        a, b = label
        return (self.qx + a * ax + b * bx, self.qy + a * ay + b * by)

    def vertices(self, labels: np.ndarray) -> np.ndarray:
        """vertex() of every row (a, b) of an integer array, as an (n, 2) array: the same
        arithmetic in the same order, so the same floats (what the world checks in W)."""
        ax, ay, bx, by = self._basis
        a, b = labels[:, 0], labels[:, 1]
        return np.stack((self.qx + a * ax + b * bx, self.qy + a * ay + b * by), axis=1)

    def coords(self, p: Point) -> tuple[float, float]:
        """Fractional label coordinates of a point."""
        ax, ay, bx, by = self._basis
        dx, dy = p[0] - self.qx, p[1] - self.qy
        det = ax * by - ay * bx
        return ((dx * by - dy * bx) / det, (ax * dy - ay * dx) / det)

    def label(self, p: Point) -> Label:
        """Label of the vertex nearest to p: C[q, theta](p) in label space.

        The nearest vertex is a corner of the lattice cell holding p; ties go to the first
        corner in a fixed order, so the choice is deterministic.
        """
        fa, fb = self.coords(p)
        ax, ay, bx, by = self._basis
        # Fast path: within 0.4 sides of the rounded corner, no other vertex (>= 0.6 away) can
        # be nearer; most points asked about are vertices of this grid, give or take rounding.
        a, b = round(fa), round(fb)
        vx, vy = self.qx + a * ax + b * bx, self.qy + a * ay + b * by
        if (vx - p[0]) ** 2 + (vy - p[1]) ** 2 < (0.4 * self.side) ** 2:
            return (a, b)
        a0, b0 = math.floor(fa), math.floor(fb)
        best: Label = (a0, b0)
        best_d = math.inf
        for da, db in ((0, 0), (1, 0), (0, 1), (1, 1)):
            a, b = a0 + da, b0 + db
            vx, vy = self.qx + a * ax + b * bx, self.qy + a * ay + b * by
            d = (vx - p[0]) ** 2 + (vy - p[1]) ** 2
            if d < best_d - 1e-18:
                best, best_d = (a, b), d
        return best

    def snap(self, xs: Iterable[float], ys: Iterable[float], tol: float) -> list[Label | None]:
        """For each point, the label of the vertex within `tol` sides of it, else None."""
        lim = self._snap_limit(tol)
        return [self._snapped(x, y, lim) for x, y in zip(xs, ys, strict=True)]

    def snap_point(self, x: float, y: float, tol: float) -> Label | None:
        """snap() for one point, without the lists (the world asks it for every robot and
        step)."""
        return self._snapped(x, y, self._snap_limit(tol))

    def _snap_limit(self, tol: float) -> float:
        if not tol < 0.4:
            raise ValueError(f"snap tolerance must be below 0.4 sides, got {tol}")
        return tol * self.side

    def _snapped(self, x: float, y: float, lim: float) -> Label | None:
        """With tol < 0.4 the vertex within `lim`, if any, is the rounded corner of label()'s
        fast path, so this is label() plus a distance check."""
        ax, ay, bx, by = self._basis
        qx, qy = self.qx, self.qy
        det = ax * by - ay * bx
        dx, dy = x - qx, y - qy
        a, b = round((dx * by - dy * bx) / det), round((ax * dy - ay * dx) / det)
        vx, vy = qx + a * ax + b * bx, qy + a * ay + b * by
        return (a, b) if math.hypot(vx - x, vy - y) <= lim else None

    def snap_array(self, points: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """snap() of every row (x, y) of an (n, 2) array, as numpy does it for many at once:
        the labels (n, 2) and whether each point is within `tol` sides of its vertex."""
        lim = self._snap_limit(tol)
        ax, ay, bx, by = self._basis
        det = ax * by - ay * bx
        dx, dy = points[:, 0] - self.qx, points[:, 1] - self.qy
        a = np.rint((dx * by - dy * bx) / det).astype(np.int64)
        b = np.rint((ax * dy - ay * dx) / det).astype(np.int64)
        labels = np.stack((a, b), axis=1)
        near = self.vertices(labels) - points
        return labels, np.hypot(near[:, 0], near[:, 1]) <= lim

    def nearest(self, p: Point) -> Point:
        return self.vertex(self.label(p))

    def offset_from_vertex(self, p: Point) -> float:
        """Distance from p to the nearest vertex."""
        v = self.nearest(p)
        return math.hypot(v[0] - p[0], v[1] - p[1])

    def labels_within(self, p: Point, radius: float) -> Iterator[Label]:
        """Labels of all vertices within `radius` of p (inclusive, with a tiny tolerance)."""
        fa, fb = self.coords(p)
        # A ball of radius R spans at most R / (r sin 60) cells in each skew coordinate.
        span = int(math.ceil(radius / (self.side * math.sin(SIXTY)))) + 1
        lim = (radius * (1.0 + 1e-9) + 1e-12) ** 2
        ca, cb = int(round(fa)), int(round(fb))
        ax, ay, bx, by = self._basis
        px, py = p
        for a in range(ca - span, ca + span + 1):
            for b in range(cb - span, cb + span + 1):
                vx, vy = self.qx + a * ax + b * bx, self.qy + a * ay + b * by
                if (vx - px) ** 2 + (vy - py) ** 2 <= lim:
                    yield (a, b)

    def distance_to(self, other: Grid) -> tuple[float, float]:
        """(heading difference in radians, distance between the q points): 0, 0 means equal."""
        return (
            heading_difference(self.theta, other.theta),
            math.hypot(self.qx - other.qx, self.qy - other.qy),
        )


def same_lattice(a: Grid, b: Grid, tolerance: float) -> bool:
    """Both describe one vertex set, up to `tolerance` (radians, sides): q may differ by any
    lattice vector, theta by any multiple of 60 degrees."""
    return (
        heading_difference(a.theta, b.theta) <= tolerance
        and a.offset_from_vertex(b.q) <= tolerance * a.side
    )


@dataclass(frozen=True)
class LabelMap:
    """One grid's labels as another's, for two grids of one lattice: label (a, b) is
    o + a*u + b*v, integers only, so it is exact however far the label lies from q (rounding
    would grow with the distance if each vertex went through a point). Radio fragments carry
    labels of the sender's grid; a receiver maps each message's with one of these."""

    o: Label
    u: Label
    v: Label

    @property
    def identity(self) -> bool:
        return self.o == (0, 0) and self.u == (1, 0) and self.v == (0, 1)

    def __call__(self, label: Label) -> Label:
        (ox, oy), (ux, uy), (vx, vy) = self.o, self.u, self.v
        a, b = label
        return (ox + a * ux + b * vx, oy + a * uy + b * vy)

    @functools.cached_property
    def turn(self) -> tuple[int, ...]:
        """Direction i of the source grid is direction turn[i] of the target's."""
        (ux, uy), (vx, vy) = self.u, self.v
        return tuple(NEIGHBOUR_OFFSETS.index((a * ux + b * vx, a * uy + b * vy))
                     for a, b in NEIGHBOUR_OFFSETS)

    def mask(self, mask: int) -> int:
        """A 6-bit mask over the source's directions (bit i: NEIGHBOUR_OFFSETS[i]) as one over
        the target's."""
        return sum(1 << j for i, j in enumerate(self.turn) if mask >> i & 1)


def label_map(src: Grid, dst: Grid, tolerance: float) -> LabelMap | None:
    """The map from `src`'s labels to `dst`'s, or None when they are not one lattice within
    `tolerance` (radians, sides)."""
    if not same_lattice(dst, src, tolerance):
        return None
    o = dst.label(src.vertex((0, 0)))
    e1, e2 = dst.label(src.vertex((1, 0))), dst.label(src.vertex((0, 1)))
    return LabelMap(o, (e1[0] - o[0], e1[1] - o[1]), (e2[0] - o[0], e2[1] - o[1]))


def neighbours(label: Label) -> list[Label]:
    a, b = label
    return [(a + da, b + db) for da, db in NEIGHBOUR_OFFSETS]


def is_neighbour(a: Label, b: Label) -> bool:
    return (b[0] - a[0], b[1] - a[1]) in _OFFSET_SET

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from trigrid_agent.grid import (
    NEIGHBOUR_OFFSETS,
    Grid,
    heading_difference,
    is_neighbour,
    label_map,
    mean_heading,
    neighbours,
    same_lattice,
)

coord = st.floats(-50, 50, allow_nan=False)
angle = st.floats(0, 2 * math.pi, allow_nan=False)


def brute_nearest(g: Grid, p):
    fa, fb = g.coords(p)
    best = None
    for a in range(math.floor(fa) - 3, math.floor(fa) + 4):
        for b in range(math.floor(fb) - 3, math.floor(fb) + 4):
            v = g.vertex((a, b))
            d = math.dist(v, p)
            if best is None or d < best[0]:
                best = (d, (a, b))
    return best


@given(angle, coord, coord, st.floats(0.2, 5), coord, coord)
def test_nearest_vertex_is_the_closest(theta, qx, qy, side, px, py):
    g = Grid(theta, qx, qy, side)
    d_best, _ = brute_nearest(g, (px, py))
    v = g.nearest((px, py))
    assert math.dist(v, (px, py)) == pytest.approx(d_best, abs=1e-9)
    assert math.dist(v, (px, py)) <= side / math.sqrt(3) + 1e-9


@given(angle, coord, coord, st.integers(-20, 20), st.integers(-20, 20))
def test_labels_round_trip_and_neighbours_are_one_side_away(theta, qx, qy, a, b):
    g = Grid(theta, qx, qy, 1.5)
    assert g.label(g.vertex((a, b))) == (a, b)
    here = g.vertex((a, b))
    ns = neighbours((a, b))
    assert len(set(ns)) == 6
    for n in ns:
        assert math.dist(g.vertex(n), here) == pytest.approx(1.5)
        assert is_neighbour((a, b), n)
    assert not is_neighbour((a, b), (a + 1, b + 1))


@given(angle, coord, coord, coord, coord, st.floats(0.1, 4))
def test_labels_within_matches_brute_force(theta, qx, qy, px, py, radius):
    g = Grid(theta, qx, qy, 1.0)
    got = set(g.labels_within((px, py), radius))
    fa, fb = g.coords((px, py))
    want = {
        (a, b)
        for a in range(int(fa) - 10, int(fa) + 11)
        for b in range(int(fb) - 10, int(fb) + 11)
        if math.dist(g.vertex((a, b)), (px, py)) <= radius
    }
    assert want <= got
    assert all(math.dist(g.vertex(lb), (px, py)) <= radius * (1 + 1e-6) for lb in got)


def test_grid_is_sixty_degree_symmetric():
    g = Grid(0.3, 1.0, 2.0, 1.0)
    h = Grid(0.3 + math.pi / 3, 1.0, 2.0, 1.0)
    for lb in [(0, 0), (3, -2), (-4, 7)]:
        v = g.vertex(lb)
        assert math.dist(h.nearest(v), v) < 1e-9
    assert heading_difference(0.3, 0.3 + math.pi / 3) == pytest.approx(0, abs=1e-12)
    assert same_lattice(g, h, 1e-9)
    shifted = Grid(0.3, *g.vertex((5, -3)), 1.0)
    assert same_lattice(g, shifted, 1e-9)
    assert not same_lattice(g, Grid(0.3, 1.5, 2.0, 1.0), 1e-3)


def test_mean_heading_respects_the_wrap():
    # 1 and 59 degrees describe nearly the same grid: the mean is 0 (mod 60), not 30.
    m = mean_heading([math.radians(1), math.radians(59)])
    assert heading_difference(m, 0.0) < 1e-9
    assert mean_heading([0.2, 0.2, 0.2]) == pytest.approx(0.2)
    rng = np.random.default_rng(1)
    for _ in range(50):
        t = rng.uniform(0, math.pi / 3)
        spread = rng.normal(0, 0.05, 5)
        assert heading_difference(mean_heading(t + spread), t + spread.mean()) < 1e-2


def test_offsets_are_the_six_unit_moves():
    g = Grid(0.0, 0.0, 0.0, 1.0)
    angles = sorted(round(math.degrees(math.atan2(*reversed(g.vertex(o)))) % 360)
                    for o in NEIGHBOUR_OFFSETS)
    assert angles == [0, 60, 120, 180, 240, 300]


@given(angle, coord, coord, st.floats(0.2, 5), st.integers(-30, 30), st.integers(-30, 30),
       st.floats(0, 0.6), angle)
def test_label_fast_path_and_snap_agree_with_the_nearest_vertex(theta, qx, qy, side, a, b,
                                                                 r, phi):
    """Points at distance r (sides) from vertex (a, b): label() is the nearest vertex,
    snap() is that label when it is within the tolerance and None otherwise."""
    g = Grid(theta, qx, qy, side)
    v = g.vertex((a, b))
    p = (v[0] + r * side * math.cos(phi), v[1] + r * side * math.sin(phi))
    d_best, _ = brute_nearest(g, p)
    lb = g.label(p)
    assert math.dist(g.vertex(lb), p) == pytest.approx(d_best, abs=1e-9)
    (snapped,) = g.snap([p[0]], [p[1]], 0.25)
    if math.dist(g.vertex(lb), p) <= 0.25 * side * (1 - 1e-9):
        assert snapped == lb
    elif math.dist(g.vertex(lb), p) > 0.25 * side * (1 + 1e-9):
        assert snapped is None


def test_vertices_and_snap_for_arrays_are_vertex_and_snap_point_of_each():
    """The array forms (the world works out T^ with them) give the very floats and labels
    of the one-point forms, far from q too."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        g = Grid(float(rng.uniform(0, math.pi)), float(rng.uniform(-50, 50)),
                 float(rng.uniform(-50, 50)), float(rng.uniform(0.2, 5)))
        labels = rng.integers(-3000, 3000, size=(200, 2))
        xy = g.vertices(labels)
        assert [tuple(p) for p in xy.tolist()] == [g.vertex(tuple(lb)) for lb in labels.tolist()]
        points = xy + rng.normal(0, 0.02 * g.side, size=xy.shape)
        got, near = g.snap_array(points, 0.02)
        want = [g.snap_point(x, y, 0.02) for x, y in points.tolist()]
        assert [tuple(lb) if ok else None for lb, ok in zip(got.tolist(), near, strict=True)
                ] == want
        assert 0 < near.sum() < len(near)


def test_snap_refuses_a_tolerance_it_cannot_honour():
    with pytest.raises(ValueError, match="below 0.4"):
        Grid(0.0, 0.0, 0.0, 1.0).snap([0.0], [0.0], 0.5)


@given(st.integers(0, 5), st.integers(-9, 9), st.integers(-9, 9), angle, coord, coord,
       st.floats(1e-3, 1e3), st.integers(-4000, 4000), st.integers(-4000, 4000))
def test_a_label_map_is_exact_however_far_the_label(k, da, db, theta, qx, qy, side, a, b):
    """Radio fragments carry the sender's labels: mapped, each must name the very vertex the
    sender meant, thousands of sides away, and an edge direction the same edge."""
    old = Grid(theta, qx, qy, side)
    new = Grid(theta + k * math.pi / 3, *old.vertex((da, db)), side)
    relabel = label_map(old, new, 1e-9)
    assert relabel is not None and relabel.identity == (k % 6 == 0 and (da, db) == (0, 0))
    mine = relabel((a, b))
    assert math.dist(new.vertex(mine), old.vertex((a, b))) < 1e-6 * side * (1 + abs(a) + abs(b))
    for i, (ea, eb) in enumerate(NEIGHBOUR_OFFSETS):
        ta, tb = NEIGHBOUR_OFFSETS[relabel.turn[i]]
        assert relabel((a + ea, b + eb)) == (mine[0] + ta, mine[1] + tb)
        assert relabel.mask(1 << i) == 1 << relabel.turn[i]
    assert relabel.mask(0b111111) == 0b111111


def test_no_label_map_between_two_lattices():
    g = Grid(0.2, 0.0, 0.0, 1.0)
    assert label_map(g, Grid(0.2, 0.5, 0.0, 1.0), 1e-6) is None     # shifted off the vertices
    assert label_map(g, Grid(0.25, 0.0, 0.0, 1.0), 1e-6) is None    # turned off the lattice
    assert label_map(g, Grid(0.2, 0.0, 0.0, 1.0), 1e-6).identity

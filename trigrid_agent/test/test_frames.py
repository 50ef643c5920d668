import math

import numpy as np
import pytest

from trigrid_agent.frames import Frame, Link
from trigrid_agent.grid import Grid, same_lattice


def test_link_frames_carry_a_grid_between_private_frames_exactly():
    rng = np.random.default_rng(7)
    for _ in range(200):
        pi, pj = rng.uniform(-10, 10, 2), rng.uniform(-10, 10, 2)
        fi = Frame(rng.uniform(0, 2 * math.pi), *rng.uniform(-5, 5, 2))
        fj = Frame(rng.uniform(0, 2 * math.pi), *rng.uniform(-5, 5, 2))
        # Robot i's grid, in its own frame.
        gi = Grid(rng.uniform(0, math.pi), *rng.uniform(-20, 20, 2), 1.0)
        # What each robot measures of the other, in its own frame.
        d = float(np.hypot(*(pj - pi)))
        world_bearing_ij = math.atan2(pj[1] - pi[1], pj[0] - pi[0])
        li = Link(fi.from_world(tuple(pi)), d, fi.angle_from_world(world_bearing_ij))
        lj = Link(fj.from_world(tuple(pj)), d, fj.angle_from_world(world_bearing_ij + math.pi))
        # i encodes, j decodes.
        x, y = li.encode_point(gi.qx, gi.qy)
        theta_link = li.encode_angle(gi.theta)
        qx, qy = lj.decode_point(x, y)
        gj = Grid(lj.decode_angle(theta_link), float(qx), float(qy), 1.0)
        # The same physical grid, seen in the world frame.
        wi = Grid(fi.angle_to_world(gi.theta), *fi.to_world(gi.q), 1.0)
        wj = Grid(fj.angle_to_world(gj.theta), *fj.to_world(gj.q), 1.0)
        assert same_lattice(wi, wj, 1e-9)
        assert math.dist(wi.q, wj.q) < 1e-9


def test_frame_round_trip():
    f = Frame(1.1, 3.0, -2.0)
    p = (0.5, 7.25)
    assert math.dist(f.from_world(f.to_world(p)), p) < 1e-12
    assert f.angle_from_world(f.angle_to_world(0.4)) == pytest.approx(0.4)

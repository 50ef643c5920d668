"""Eq. (1) and the rule that ends stage 1, on hand-made grids."""

import pytest

from trigrid_agent.consensus import Agreement, average, within
from trigrid_agent.grid import Grid, heading_difference


def test_average_is_eq_1():
    own = Grid(0.1, 0.0, 0.0, 1.0)
    others = [Grid(0.2, 3.0, 0.0, 1.0), Grid(0.3, 0.0, 3.0, 1.0)]
    g = average(own, others)
    assert g.q == pytest.approx((1.0, 1.0))
    assert heading_difference(g.theta, 0.2) < 1e-3


def test_agreement_needs_consecutive_settled_steps_and_a_neighbour():
    g = Grid(0.1, 0.0, 0.0, 1.0)
    a = Agreement(tolerance=1e-6, agree_steps=3)
    assert not a.update(g, g, [g], 0.0)
    assert not a.update(g, g, [g], 0.0)
    assert not a.update(g, g, [Grid(0.2, 0.0, 0.0, 1.0)], 0.0)  # a neighbour disagrees
    assert a.settled == 0
    assert not a.update(g, g, [], 0.0)  # heard nobody
    for _ in range(2):
        assert not a.update(g, g, [g], 0.0)
    assert a.update(g, g, [g], 0.0)
    alone = Agreement(1e-6, 1, need_neighbours=False)
    assert alone.update(g, g, [], 0.0)
    assert not Agreement(1e-6, 1).update(g, g, [g], 0.5)  # it moved
    assert within(g, Grid(0.1 + 1e-7, 1e-7, 0.0, 1.0), 1e-6)

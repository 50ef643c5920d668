from collections import Counter

import numpy as np

from trigrid_agent.messages import OPEN, VISITED
from trigrid_agent.policy.paper import choose_next
from trigrid_agent.robot_map import RobotMap


def test_eq_4_prefers_unvisited_and_draws_uniformly():
    m = RobotMap()
    cands = [(1, 0), (0, 1), (-1, 1), (-1, 0)]
    m.mark((1, 0), VISITED)
    m.mark((0, 1), VISITED)
    m.mark((-1, 1), OPEN)
    m.mark((-1, 0), OPEN)
    rng = np.random.default_rng(0)
    picks = Counter(choose_next(cands, m, rng) for _ in range(4000))
    assert set(picks) == {(-1, 1), (-1, 0)}
    assert abs(picks[(-1, 1)] - 2000) < 200


def test_eq_4_random_neighbour_when_all_visited_but_some_vertex_is_not():
    m = RobotMap()
    cands = [(1, 0), (0, 1), (-1, 1)]
    for c in cands:
        m.mark(c, VISITED)
    m.mark((9, 9), OPEN)  # known unvisited, far away
    rng = np.random.default_rng(0)
    picks = Counter(choose_next(cands, m, rng) for _ in range(3000))
    assert set(picks) == set(cands)
    assert min(picks.values()) > 800


def test_eq_5_stops_when_nothing_unvisited_is_known():
    m = RobotMap()
    cands = [(1, 0), (0, 1)]
    for c in cands:
        m.mark(c, VISITED)
    assert choose_next(cands, m, np.random.default_rng(0)) is None
    assert choose_next([], m, np.random.default_rng(0)) is None


def test_draw_does_not_depend_on_candidate_order():
    cands = [(1, 0), (0, 1), (-1, 1), (-1, 0)]
    for seed in range(50):                 # unvisited ones and, with (9, 9), visited ones
        for marks in ([], [(0, 1), (-1, 1), (-1, 0)]):
            mm = RobotMap()
            for c in [(1, 0), *marks]:
                mm.mark(c, VISITED)
            mm.mark((9, 9), OPEN)
            ra, rb = np.random.default_rng(seed), np.random.default_rng(seed)
            a = [choose_next(cands, mm, ra) for _ in range(20)]
            b = [choose_next(list(reversed(cands)), mm, rb) for _ in range(20)]
            assert a == b
            assert len(set(a)) > 1          # it is a draw, not a fixed pick

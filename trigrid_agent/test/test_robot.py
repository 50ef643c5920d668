"""One robot's step, as the world drives it."""

from __future__ import annotations

import pytest

from trigrid_agent.grid import Grid
from trigrid_agent.messages import BLOCKED, OPEN, SEARCH, VISITED, Observation, SensedVertex
from trigrid_agent.robot import Robot, RobotParams

STEP = 5


def test_a_search_robot_off_its_grid_gets_back_onto_it_before_it_searches():
    """A robot whose stage-1 move was refused stands between vertices: it first steps to the
    nearest free vertex it senses, and counts nothing as visited meanwhile."""
    r = Robot(1, RobotParams(team_size=1), seed=0)
    r.stage, r.origin, r.grid = SEARCH, 1, Grid(0.0, 0.0, 0.0, 1.0)
    sensed = tuple(SensedVertex(a, b, True, True) for a, b in [(0, 0), (1, 0), (0, 1)])
    for off, want in [(0.3, (0.0, 0.0)), (0.6, (1.0, 0.0))]:
        reply = r.step(Observation(STEP, 1, off, 0.0, False, sensed=sensed), [])
        assert (reply.status.x, reply.status.y) == pytest.approx(want)
        assert r.robot_map.states == {} and not reply.status.stopped
    reply = r.step(Observation(STEP + 1, 1, 1e-6, 0.0, True, sensed=sensed), [])
    assert r.robot_map.get((0, 0)) == VISITED          # on the vertex: the search goes on


def test_a_sensing_the_world_names_again_is_not_taken_in_again(monkeypatch):
    """Back where it sensed the same (the same sensed_key), a robot reuses its candidates and
    the free neighbours it cannot reach; another key, or none (ROS), is taken in afresh."""
    from dataclasses import replace

    r = Robot(1, RobotParams(team_size=1), seed=0)
    r.stage, r.origin, r.grid = SEARCH, 1, Grid(0.0, 0.0, 0.0, 1.0)
    sensed = (SensedVertex(0, 0, True, True), SensedVertex(1, 0, True, True),
              SensedVertex(0, 1, True, False), SensedVertex(-1, 0, False, False),
              SensedVertex(2, 0, True, True))
    obs = Observation(STEP, 1, 0.0, 0.0, True, sensed=sensed, sensed_key="here")
    r.step(obs, [])
    want = (((1, 0),), ((0, 1),))
    assert r._take_in(obs, (0, 0), r.grid) == want
    assert [r.robot_map.get(v) for v in [(-1, 0), (1, 0), (0, 1), (2, 0)]] == [BLOCKED, OPEN, 0, 0]

    def afresh(self, sensed, grid):
        raise AssertionError("took the sensing in again")

    monkeypatch.setattr(Robot, "_sensed_labels", afresh)
    assert r._take_in(obs, (0, 0), r.grid) == want
    for other in (replace(obs, sensed_key="elsewhere"), replace(obs, sensed_key=None)):
        with pytest.raises(AssertionError, match="again"):
            r._take_in(other, (0, 0), r.grid)


def test_a_robot_keeps_the_geometry_of_the_steps_a_message_may_still_come_from():
    """A message sent at step s arrives by s + 1 + max_delay and is decoded with the links
    of step s: a robot keeps those steps' geometry and forgets older ones, also when an
    observation comes late (out of order) now and then."""
    params = RobotParams(team_size=1, max_delay=2)
    r = Robot(1, params, seed=0)
    keep = params.max_delay + 3
    for k in range(40):
        r.step(Observation(k, 1, 0.0, 0.0, False), [])
        assert sorted(r._geometry) == list(range(max(0, k - keep + 1), k + 1))
    for k in range(40, 80):                                # every other one a stray old step
        r.step(Observation(k, 1, 0.0, 0.0, False), [])
        r.step(Observation(k - 10, 1, 0.0, 0.0, False), [])
        assert len(r._geometry) <= 2 * keep and max(r._geometry) == k
        assert set(range(k - keep + 1, k + 1)) <= set(r._geometry)

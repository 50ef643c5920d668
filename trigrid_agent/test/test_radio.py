"""What one robot sends another names the same vertices and edges in both private frames,
whichever basis of the one lattice each robot's grid happens to use."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from trigrid_agent.frames import Frame, Link
from trigrid_agent.grid import NEIGHBOUR_OFFSETS, Grid
from trigrid_agent.messages import BLOCKED, OPEN, SEARCH, VISITED, Observation
from trigrid_agent.robot import Robot, RobotParams
from trigrid_agent.robot_map import PeerLedger

WORLD = Grid(0.31, 0.4, 0.2, 1.0)
FRAMES = {1: Frame(0.7, 1.0, -2.0), 2: Frame(2.9, -3.0, 4.0)}
AT = {1: WORLD.vertex((0, 0)), 2: WORLD.vertex((1, 1))}
STEP = 5


def robot(i: int, turn: int, shift: tuple[int, int]) -> Robot:
    """Robot i in stage 2 on the world grid, expressed in its frame with its own basis."""
    f = FRAMES[i]
    r = Robot(i, RobotParams(team_size=2, policy="cycle", mode="patrol"), seed=0)
    r.stage, r.origin = SEARCH, 1
    r.grid = Grid(f.angle_from_world(WORLD.theta + turn * math.pi / 3),
                  *f.from_world(WORLD.vertex(shift)), 1.0)
    other = 3 - i
    d = math.dist(AT[i], AT[other])
    bearing = math.atan2(AT[other][1] - AT[i][1], AT[other][0] - AT[i][0])
    r._geometry[STEP] = (f.from_world(AT[i]),
                         {other: Link(f.from_world(AT[i]), d, f.angle_from_world(bearing))})
    r.peers[other] = PeerLedger(stage=SEARCH, origin=1)
    return r


def world_point(r: Robot, label: tuple[int, int]) -> tuple[float, float]:
    assert r.grid is not None
    return FRAMES[r.robot_id].to_world(r.grid.vertex(label))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 5), st.integers(0, 5), st.tuples(st.integers(-50, 50), st.integers(-50, 50)),
       st.tuples(st.integers(-50, 50), st.integers(-50, 50)),
       st.lists(st.tuples(st.integers(-300, 300), st.integers(-300, 300),
                          st.sampled_from([BLOCKED, OPEN, VISITED]), st.integers(0, 63)),
                min_size=1, max_size=20, unique_by=lambda t: t[:2]))
def test_fragments_name_the_same_vertices_and_edges_in_any_basis(k1, k2, s1, s2, marks):
    sender, receiver = robot(2, k2, s2), robot(1, k1, s1)
    for a, b, state, mask in marks:
        sender.robot_map.mark((a, b), state)
        sender.edges.mark((a, b), 1 + mask)
    own = FRAMES[2].from_world(AT[2])
    (message,) = sender._reply(Observation(STEP, 2, *own, True), own, sender.grid).outbox
    got = receiver._decode(message)
    assert got is not None and receiver.rejected_entries == 0
    assert len(got.entries) == len(got.edges) == len(marks)
    for (a, b, state, mask), (label, got_state), (edge_label, got_mask) in zip(
            marks, got.entries, got.edges, strict=True):
        assert got_state == state and edge_label == label
        assert math.dist(world_point(receiver, label), world_point(sender, (a, b))) < 1e-6
        blocked = sorted(world_point(sender, (a + da, b + db))
                         for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS) if mask >> i & 1)
        seen = sorted(world_point(receiver, (label[0] + da, label[1] + db))
                      for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS) if (got_mask - 1) >> i & 1)
        assert len(blocked) == len(seen)
        assert all(math.dist(p, q) < 1e-6 for p, q in zip(blocked, seen, strict=True))


@given(st.integers(0, 5), st.tuples(st.integers(-3, 3), st.integers(-3, 3)))
def test_sensed_labels_follow_a_robot_onto_another_basis_of_its_lattice(turn, shift):
    """The world labels what it sensed on the grid the robot reported; a robot that has just
    adopted another basis of the same lattice reads those labels as its new grid's."""
    from trigrid_agent.messages import SensedVertex

    r = robot(1, 0, (0, 0))
    sensed_on = r._sensed_grid = r.grid
    adopted = Grid(sensed_on.theta + turn * math.pi / 3, *sensed_on.vertex(shift), 1.0)
    sensed = tuple(SensedVertex(a, b, True, True) for a, b in [(0, 0), (1, 0), (-1, 1), (2, -3)])
    got = r._sensed_labels(sensed, adopted)
    assert got == [adopted.label(sensed_on.vertex(sv.label)) for sv in sensed]
    assert r._sensed_labels(sensed, sensed_on) == [sv.label for sv in sensed]

"""The stage-2 policies on hand-built maps: exact choices, the stop rule, completion (whole
runs: tests/test_policy_runs.py)."""

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trigrid_agent import policy
from trigrid_agent.grid import NEIGHBOUR_OFFSETS, Grid, neighbours
from trigrid_agent.messages import BLOCKED, OPEN, VISITED
from trigrid_agent.policy import paths
from trigrid_agent.policy.base import View
from trigrid_agent.robot_map import RobotMap

GRID = Grid(0.0, 0.0, 0.0, 1.0)


def corridor(length: int, visited: range, open_: tuple[int, ...]) -> RobotMap:
    """A straight corridor of labels (a, 0), walls (BLOCKED) on both sides."""
    m = RobotMap()
    for a in range(-1, length + 1):
        m.mark((a, 1), BLOCKED)
        m.mark((a, -1), BLOCKED)
    m.mark((-1, 0), BLOCKED)
    m.mark((length, 0), BLOCKED)
    for a in visited:
        m.mark((a, 0), VISITED)
    for a in open_:
        m.mark((a, 0), OPEN)
    return m


def view(m: RobotMap, here, others=None, claims=None, unreachable=()) -> View:
    cands = tuple(w for w in neighbours(here) if m.get(w) >= OPEN and w not in unreachable)
    return View(here, cands, m, GRID, tuple(unreachable), others or {}, claims or {}, 0)


def visited_among_open(here) -> RobotMap:
    """A map of one visited vertex with its six neighbours open."""
    m = RobotMap()
    m.mark(here, VISITED)
    for w in neighbours(here):
        m.mark(w, OPEN)
    return m


def brute_distances(m: RobotMap, sources):
    dist = {s: 0 for s in sources}
    queue = deque(sources)
    while queue:
        u = queue.popleft()
        for w in neighbours(u):
            if w not in dist and m.get(w) >= OPEN:
                dist[w] = dist[u] + 1
                queue.append(w)
    return dist


def test_registry_and_bad_names():
    assert policy.POLICIES[0] == "paper"
    assert {"paper", "nearest", "spread", "split"} <= set(policy.POLICIES)
    with pytest.raises(ValueError, match="choose one of paper, nearest"):
        policy.check("greedy")
    with pytest.raises(ValueError):
        policy.make("", np.random.default_rng(0))


@pytest.mark.parametrize("name", policy.SEARCH_POLICIES)
def test_every_policy_keeps_the_stop_rule(name):
    m = corridor(5, range(5), ())
    p = policy.make(name, np.random.default_rng(0), 1)
    assert p.choose(view(m, (2, 0))) is None


@pytest.mark.parametrize("name", ["nearest", "spread", "split"])
def test_walks_a_shortest_path_to_the_nearest_unvisited_vertex(name):
    # visited 0..9, unvisited at 1 (distance 5 from 6) and 13 (distance 7 from 6); 10-12 unknown
    m = corridor(14, range(2, 10), (1, 13))
    p = policy.make(name, np.random.default_rng(3), 1)
    here, walk = (6, 0), []
    for _ in range(5):
        here = p.choose(view(m, here))
        walk.append(here[0])
    assert walk == [5, 4, 3, 2, 1]


def test_the_paper_policy_steps_at_random_there():
    m = corridor(14, range(2, 10), (1, 13))
    rng = np.random.default_rng(0)
    picks = {policy.make("paper", rng).choose(view(m, (6, 0))) for _ in range(50)}
    assert picks == {(5, 0), (7, 0)}


@pytest.mark.parametrize("name", ["nearest", "spread", "split"])
def test_a_robot_walled_in_with_what_it_visited_stops(name):
    """A pocket of three visited vertices, walled all round, and far off an unvisited vertex
    a teammate saw, walled in too: no way leads there, so the robot stops (eq. 5 for what it
    can reach); with a gap in its wall (an unknown vertex) it goes on looking."""
    m = corridor(3, range(3), ())
    m.mark((9, 9), OPEN)
    for w in neighbours((9, 9)):
        m.mark(w, BLOCKED)
    assert paths.enclosed(m, (1, 0))
    p = policy.make(name, np.random.default_rng(0), 1)
    for _ in range(3):
        assert p.choose(view(m, (1, 0))) is None
    gap = RobotMap()
    for lb, st_ in m.states.items():
        if lb != (1, 1):
            gap.mark(lb, st_)
    assert not paths.enclosed(gap, (1, 0))
    p = policy.make(name, np.random.default_rng(0), 1)
    assert p.choose(view(gap, (1, 0))) is not None


def test_the_paper_policy_walks_on_in_a_pocket():
    m = corridor(3, range(3), ())
    m.mark((9, 9), OPEN)
    rng = np.random.default_rng(0)
    assert {policy.make("paper", rng).choose(view(m, (1, 0))) for _ in range(30)} == {
        (0, 0), (2, 0)}


def test_nearest_avoids_an_edge_it_saw_blocked():
    # an open triangle of visited vertices; the direct edge (0,0)->(1,0) leaves W
    m = RobotMap()
    for v in [(0, 0), (1, 0), (0, 1), (1, 1)]:
        m.mark(v, VISITED)
    m.mark((2, 0), OPEN)
    for w in {n for v in [(0, 0), (1, 0), (0, 1), (1, 1), (2, 0)] for n in neighbours(v)}:
        if m.get(w) == 0:
            m.mark(w, BLOCKED)
    p = policy.make("nearest", np.random.default_rng(0))
    nxt = p.choose(view(m, (0, 0), unreachable=((1, 0),)))
    assert nxt == (0, 1)                              # around, not through the blocked edge
    assert ((0, 0), (1, 0)) in p.blocked


def test_spread_takes_the_unvisited_neighbour_farthest_from_a_robot_it_perceives():
    m = RobotMap()
    m.mark((0, 0), VISITED)
    for w in neighbours((0, 0)):
        m.mark(w, OPEN)
    other = GRID.vertex((1, 0))                       # a robot on the (1, 0) side
    for seed in range(20):
        p = policy.make("spread", np.random.default_rng(seed))
        assert p.choose(view(m, (0, 0), others={2: other})) == (-1, 0)
    plain = {policy.make("spread", np.random.default_rng(s)).choose(view(m, (0, 0)))
             for s in range(40)}
    assert len(plain) == 6                            # alone, it draws as eq. (4) does


def test_split_sends_two_robots_that_hear_each_other_to_different_ends():
    # both know the same corridor: unvisited at 0 and at 12; robot 1 at 5, robot 2 at 7
    m = corridor(13, range(1, 12), (0, 12))
    p1 = policy.make("split", np.random.default_rng(0), 1)
    p2 = policy.make("split", np.random.default_rng(0), 2)
    assert p1.choose(view(m, (5, 0), others={2: GRID.vertex((7, 0))})) == (4, 0)
    assert p2.choose(view(m, (7, 0), others={1: GRID.vertex((5, 0))})) == (8, 0)
    assert p1.target == (0, 0) and p2.target == (12, 0)
    # nearest alone would send robot 2 the same way as robot 1 when it is nearer to 0
    m2 = corridor(13, range(1, 12), (0, 12))
    alone = policy.make("nearest", np.random.default_rng(0), 2)
    assert alone.choose(view(m2, (5, 0))) == (4, 0)
    p2b = policy.make("split", np.random.default_rng(0), 2)
    assert p2b.choose(view(m2, (5, 0), others={1: GRID.vertex((4, 0))})) == (6, 0)


def test_split_respects_a_declared_target():
    # a corridor 0..12 (unvisited at both ends) with a side branch up from 6, where robot 1
    # stands at its far end: both ends are nearer to robot 2 (at 5) than to robot 1 (9 steps)
    free = {(a, 0) for a in range(13)} | {(6, 1), (6, 2), (6, 3)}
    m = RobotMap()
    for v in sorted(free):
        m.mark(v, OPEN if v in ((0, 0), (12, 0)) else VISITED)
    for w in {w for v in free for w in neighbours(v)} - free:
        m.mark(w, BLOCKED)
    robot1 = {1: GRID.vertex((6, 3))}
    p2 = policy.make("split", np.random.default_rng(0), 2)
    assert p2.choose(view(m, (5, 0), others=robot1)) == (4, 0)     # the nearer end, 0
    # ... but robot 1 declared it is headed for 1, next to 0: robot 2 takes the other end
    p2 = policy.make("split", np.random.default_rng(0), 2)
    assert p2.choose(view(m, (5, 0), others=robot1, claims={1: (1, 0)})) == (6, 0)
    assert p2.target == (12, 0)


def test_split_without_ground_of_its_own_heads_where_fewest_robots_are_nearer():
    # robot 3 at 10 owns neither end: robots 1 and 2 (at 9, 8) are nearer to 0, robot 4 (at
    # 13) is nearer to 20. It is least outdone at 0 (8 steps for them, 10 for it, against 7
    # and 10 at 20), but two robots are ahead of it there and one at 20: it heads for 20
    m = corridor(21, range(1, 20), (0, 20))
    others = {1: GRID.vertex((9, 0)), 2: GRID.vertex((8, 0)), 4: GRID.vertex((13, 0))}
    for seed in range(5):
        p = policy.make("split", np.random.default_rng(seed), 3)
        assert p.choose(view(m, (10, 0), others=others)) == (11, 0)
        assert p.target == (20, 0)


def test_split_alone_hugs_what_is_done_then_follows_its_heading():
    m = RobotMap()
    for v in [(0, 0), (1, -1), (2, -1)]:
        m.mark(v, VISITED)
    m.mark((2, 0), BLOCKED)                           # (1, 0) borders four done vertices
    for w in neighbours((0, 0)):
        if m.get(w) == 0:
            m.mark(w, OPEN)
    for seed in range(10):
        p = policy.make("split", np.random.default_rng(seed), 1)
        p.heading = np.deg2rad(50)                    # heading nearer (0, 1): still (1, 0)
        assert p.choose(view(m, (0, 0))) == (1, 0)
    fresh = RobotMap()
    fresh.mark((0, 0), VISITED)
    for w in neighbours((0, 0)):
        fresh.mark(w, OPEN)                           # every neighbour borders one: heading
    for heading, want in [(0.0, (1, 0)), (np.pi / 3, (0, 1)), (-2 * np.pi / 3, (0, -1)),
                          (np.pi - 0.2, (-1, 0))]:
        p = policy.make("split", np.random.default_rng(0), 1)
        p.heading = heading + 0.1
        assert p.choose(view(fresh, (0, 0))) == want


def test_split_takes_of_its_nearest_ground_what_a_sweep_would_take():
    """Robot 1 owns all six neighbours (robot 2 stands three steps off): of those, equally
    near and equally enclosed, it takes the one along its heading, whatever order its
    search found them in; a neighbour bordering more done vertices wins over the heading."""
    fresh = visited_among_open((0, 0))
    peer = {2: GRID.vertex((-3, 0))}
    for heading, want in [(0.0, (1, 0)), (np.pi / 3, (0, 1)), (-2 * np.pi / 3, (0, -1)),
                          (2 * np.pi / 3, (-1, 1))]:
        for seed in range(6):                         # the search's neighbour order varies
            p = policy.make("split", np.random.default_rng(seed), 1)
            p.heading = heading + 0.1
            assert p.choose(view(fresh, (0, 0), others=peer)) == want
            assert p.target == want
    hugged = visited_among_open((0, 0))
    for v in [(1, 1), (2, 0), (2, -1)]:
        hugged.mark(v, BLOCKED)                       # (1, 0) borders four done vertices
    for seed in range(6):
        p = policy.make("split", np.random.default_rng(seed), 1)
        p.heading = np.deg2rad(40)                    # heading nearer (0, 1): still (1, 0)
        assert p.choose(view(hugged, (0, 0), others=peer)) == (1, 0)


def strip(length: int, open_at: int) -> RobotMap:
    """Rows b = 0 and 1 of `length` columns, visited but for (open_at, 0), walled round."""
    m = RobotMap()
    cells = {(a, b) for a in range(length) for b in (0, 1)}
    for v in sorted(cells):
        m.mark(v, OPEN if v == (open_at, 0) else VISITED)
    for w in sorted({w for v in cells for w in neighbours(v)} - cells):
        m.mark(w, BLOCKED)
    return m


def test_split_plans_around_a_wall_a_teammate_saw():
    """A wall between free vertices (its edge leaves W) is seen only from beside it; the
    edges record brings a teammate's sighting: a vertex and 1 + the mask of the neighbours
    it has no free edge to. The only shortest way along row 0 crosses the wall at
    (2, 0)-(3, 0): a robot that knows of it goes round by row 1, one that does not goes
    straight through (and would find the wall only there)."""
    m = strip(7, 5)
    wall = {(2, 0): 1 + (1 << NEIGHBOUR_OFFSETS.index((1, 0)))
            + (1 << NEIGHBOUR_OFFSETS.index((0, -1)))}     # and its blocked neighbour (2, -1)
    crossing = {((2, 0), (3, 0)), ((3, 0), (2, 0))}
    for seed in range(6):
        routes = {}
        for edges in ({}, wall):
            p = policy.make("split", np.random.default_rng(seed), 1)
            v = view(m, (0, 0))
            v.edges = edges
            route = [(0, 0), p.choose(v), *p.plan]
            assert route[-1] == (5, 0)
            routes[bool(edges)] = set(zip(route, route[1:], strict=False))
        assert routes[False] & crossing                  # straight through, not knowing
        assert not routes[True] & crossing, routes[True]  # round it, knowing
    assert ((2, 0), (3, 0)) in p.blocked and ((3, 0), (2, 0)) in p.blocked
    assert ((2, 0), (2, -1)) not in p.blocked           # a blocked vertex needs no cut edge
    # entries that join the record later are taken in too
    v = view(m, (0, 0))
    v.edges = {**wall, (4, 1): 1 + (1 << NEIGHBOUR_OFFSETS.index((1, -1)))}
    p.choose(v)
    assert ((4, 1), (5, 0)) in p.blocked


def test_split_heads_away_from_q_the_teams_centre():
    fresh = visited_among_open((2, 1))
    p = policy.make("split", np.random.default_rng(0), 1)
    p.choose(view(fresh, (2, 1), others={2: GRID.vertex((3, 1))}))
    x, y = GRID.vertex((2, 1))
    assert abs(p.heading - np.arctan2(y - GRID.qy, x - GRID.qx)) < 1e-9
    before = p.heading
    p.choose(view(fresh, (2, 1), others={2: GRID.vertex((1, 1))}))
    assert p.heading == before                          # fixed once set


def test_split_on_q_heads_away_from_the_robots_it_perceived():
    fresh = visited_among_open((0, 0))
    p = policy.make("split", np.random.default_rng(0), 1)
    p.choose(view(fresh, (0, 0), others={2: GRID.vertex((-1, 0)), 3: GRID.vertex((-1, 1))}))
    assert abs(p.heading - np.deg2rad(-30)) < 1e-9     # away from their centroid


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4), st.sampled_from(
    [BLOCKED, OPEN, VISITED])), min_size=1, max_size=60), st.integers(0, 10 ** 6))
def test_searches_match_brute_force(cells, seed):
    m = RobotMap()
    for a, b, s in cells:
        m.mark((a, b), s)
    free = sorted(v for v, s in m.states.items() if s >= OPEN)
    if not free:
        return
    rng = np.random.default_rng(seed)
    start = free[int(rng.integers(len(free)))]
    dist, parent, found = paths.search(m, start, stop_at_first=False)
    assert dist == brute_distances(m, [start])
    assert set(found) == {v for v in dist if m.get(v) == OPEN and v != start}
    for v in found:
        assert len(paths.path_to(parent, start, v)) == dist[v]
    srcs = [(int(i) + 1, free[int(j)]) for i, j in
            enumerate(rng.integers(len(free), size=min(3, len(free))))]
    me = int(rng.integers(5))                        # our id among the peers' 1..3, or not
    peers = [(sid, lb) for sid, lb in srcs if sid != me]
    order = tuple(NEIGHBOUR_OFFSETS[i] for i in rng.permutation(6))
    solo, solo_parent, solo_found = paths.search(m, start, offsets=order, stop_at_first=False)
    dist_t, parent_t, mine = paths.territory(m, me, start, peers, offsets=order)
    theirs = {v: min(((brute_distances(m, [lb]).get(v, 10 ** 9), sid) for sid, lb in peers),
                     default=(10 ** 9, 10 ** 9)) for v in solo_found}
    ours = [v for v in solo_found if (solo[v], me) < theirs[v]]
    assert mine == [v for v in ours if solo[v] == min(solo[w] for w in ours)]  # the nearest
    for v in mine:                                   # the same distances and paths as alone
        assert dist_t[v] == solo[v]
        assert paths.path_to(parent_t, start, v) == paths.path_to(solo_parent, start, v)
    rank = paths.ranks(m, dist, me, peers, found)
    for v in found:
        assert rank[v] == sum((brute_distances(m, [lb]).get(v, 10 ** 9), sid) < (dist[v], me)
                              for sid, lb in peers)


def queue_bfs(m, sources, blocked, offsets, unknown, stop_at_first, limit=None):
    """The plain textbook search the policies' one loop must equal: a FIFO queue, sources
    in id order, every vertex to the first source that reaches it."""
    box = paths._box(m) if unknown else None
    dist, parent, owner, found = {}, {}, {}, []
    queue = deque()
    for sid, lb in sorted(sources):
        if lb not in dist:
            dist[lb], owner[lb] = 0, sid
            queue.append(lb)
    while queue:
        u = queue.popleft()
        if limit is not None and dist[u] >= limit:
            break
        for da, db in offsets:
            w = (u[0] + da, u[1] + db)
            s = m.get(w)
            if unknown:
                passable = s != BLOCKED and box[0] <= w[0] <= box[1] and box[2] <= w[1] <= box[3]
            else:
                passable = s >= OPEN
            if w in dist or not passable or (u, w) in blocked:
                continue
            dist[w], parent[w], owner[w] = dist[u] + 1, u, owner[u]
            if s == OPEN:
                found.append(w)
                if stop_at_first:
                    return dist, parent, owner, found
            queue.append(w)
    return dist, parent, owner, found


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(-5, 5), st.integers(-5, 5), st.sampled_from(
    [BLOCKED, OPEN, VISITED])), max_size=80), st.integers(0, 10 ** 6))
def test_the_search_loop_is_a_plain_queue_search(cells, seed):
    # paths._bfs goes level by level and keeps owners only for several sources; a run stays
    # the same only while it gives what a plain queue search gives: the same vertices,
    # parents, owners and finds in the same order, with blocked edges, unknown vertices and
    # any depth
    m = RobotMap()
    for a, b, s in cells:
        m.mark((a, b), s)
    rng = np.random.default_rng(seed)

    def label():
        return int(rng.integers(-5, 6)), int(rng.integers(-5, 6))
    blocked = set()
    for _ in range(int(rng.integers(0, 15))):
        u = label()
        da, db = NEIGHBOUR_OFFSETS[int(rng.integers(6))]
        blocked |= {(u, (u[0] + da, u[1] + db)), ((u[0] + da, u[1] + db), u)}
    order = tuple(NEIGHBOUR_OFFSETS[i] for i in rng.permutation(6))
    for k in (1, 2, 3):
        sources = [(int(rng.integers(4)), label()) for _ in range(k)]
        for unknown in (False, True):
            box = paths._box(m) if unknown else None
            for stop, limit in ((False, None), (True, None), (False, 0), (False, 2), (False, 4)):
                want = queue_bfs(m, sources, blocked, order, unknown, stop, limit)
                got = paths._bfs(m, sources, paths._cut(blocked), box, order, stop, limit)
                assert list(got[0].items()) == list(want[0].items())
                assert list(got[1].items()) == list(want[1].items())
                assert got[3] == want[3]
                if len({lb for _, lb in sources}) > 1:
                    assert got[2] == want[2]
        start = sources[0][1]
        dist, parent, _, found = queue_bfs(m, [(0, start)], blocked, order, False, False)
        assert paths.search(m, start, blocked, order, stop_at_first=False) == (dist, parent,
                                                                               found)


def test_territory_gives_every_nearest_vertex_of_its_own_however_it_was_reached():
    # visited up to one step from (0, 0), open at two and three: the twelve open vertices two
    # steps away are found from six different parents; the search stops once that level is
    # complete, and the farther ones are not among the nearest
    m = RobotMap()
    ring1 = set(neighbours((0, 0)))
    ring2 = {w for v in ring1 for w in neighbours(v)} - ring1 - {(0, 0)}
    ring3 = {w for v in ring2 for w in neighbours(v)} - ring2 - ring1
    for v in [(0, 0), *ring1]:
        m.mark(v, VISITED)
    for v in ring2 | ring3:
        m.mark(v, OPEN)
    dist, parent, mine = paths.territory(m, 1, (0, 0), [])
    assert sorted(mine) == sorted(ring2) and len(ring2) == 12
    assert all(dist[v] == 2 and len(paths.path_to(parent, (0, 0), v)) == 2 for v in mine)
    # we are robot 2; robot 1 at (3, 0) takes (2, 0), one step from it, and the two vertices
    # two steps from both of us (ties go to the lower id)
    _, _, shared = paths.territory(m, 2, (0, 0), [(1, (3, 0))])
    assert set(shared) == ring2 - {(2, 0), (2, -1), (1, 1)}
    _, _, ahead = paths.territory(m, 1, (0, 0), [(2, (3, 0))])
    assert set(ahead) == ring2 - {(2, 0)}


def test_territory_stops_once_nothing_more_can_fall_to_us():
    # a corridor of 50 open vertices; robot 1 stands between us (robot 2, at its end) and
    # all of it: the search ends once our only vertex is expanded, not at the corridor's end
    m = RobotMap()
    for a in range(50):
        m.mark((a, 0), OPEN)
    dist, _, mine = paths.territory(m, 2, (0, 0), [(1, (1, 0))])
    assert mine == []
    assert len(dist) <= 3
    _, _, alone = paths.territory(m, 2, (0, 0), [])
    assert alone == [(1, 0)]


def test_split_leaves_a_vertex_a_peer_declared_to_the_peer():
    # robot 2 at (0, 0): unvisited neighbours (1, 0) and (0, 1), both nearer (by id) to robot 1
    # at (1, 1); robot 1 declared (1, 0), so robot 2 takes (0, 1), whatever its draws
    m = RobotMap()
    for v in [(0, 0), (1, 1)]:
        m.mark(v, VISITED)
    m.mark((1, 0), OPEN)
    m.mark((0, 1), OPEN)
    for w in {n for v in [(0, 0), (1, 1), (1, 0), (0, 1)] for n in neighbours(v)}:
        if m.get(w) == 0:
            m.mark(w, BLOCKED)
    peer = {1: GRID.vertex((1, 1))}
    declared = {policy.make("split", np.random.default_rng(s), 2).choose(
        view(m, (0, 0), others=peer, claims={1: (1, 0)})) for s in range(20)}
    assert declared == {(0, 1)}
    undeclared = {policy.make("split", np.random.default_rng(s), 2).choose(
        view(m, (0, 0), others=peer)) for s in range(20)}
    assert undeclared == {(0, 1), (1, 0)}

import math

import numpy as np

from trigrid_agent.grid import Grid
from trigrid_agent.messages import CONSENSUS, RadioMessage, RobotStatus, StepReply
from trigrid_world.mapfile import parse
from trigrid_world.world import World, WorldConfig, random_starts

BOX = """name: box
boundary: [[0,0],[10,0],[10,10],[0,10]]
obstacles:
  - [[4,4],[6,4],[6,6],[4,6]]
grid: {side: 1.0}
robots: {sensing_range: 1.0, comm_range: 2.0}
start: [[1,1],[2.5,1],[8,8]]
"""


def reply(world, i, target_world, msgs=()):
    f = world.frames[i]
    tx, ty = f.from_world(target_world)
    return StepReply(tuple(msgs), RobotStatus(world.k, i, CONSENSUS, False, 0.0, 0.0, 0.0, tx, ty))


def test_random_starts_are_in_free_space_and_connected():
    wmap = parse(BOX.replace("start: [[1,1],[2.5,1],[8,8]]\n", ""))
    for seed in range(20):
        pts = random_starts(wmap, 8, np.random.default_rng(seed))
        from shapely.geometry import Point
        assert all(wmap.free.covers(Point(p)) for p in pts)
        # connected radio graph
        seen, todo = {0}, [0]
        while todo:
            a = todo.pop()
            for b in range(len(pts)):
                if b not in seen and math.dist(pts[a], pts[b]) <= wmap.comm_range:
                    seen.add(b)
                    todo.append(b)
        assert len(seen) == len(pts)


def test_a_radio_that_reaches_everywhere_places_a_team_on_a_small_region():
    """A disk of radius rc around a robot holds the region many times over: the starts are
    drawn from the region's box (about 1 draw in 30,000 of such a disk lands in W here)."""
    from shapely.geometry import Point

    wmap = parse(BOX.replace("start: [[1,1],[2.5,1],[8,8]]\n", "")
                 .replace("comm_range: 2.0", "comm_range: 1000.0"))
    for seed in range(5):
        pts = random_starts(wmap, 12, np.random.default_rng(seed))
        assert len(pts) == 12 and all(wmap.free.covers(Point(p)) for p in pts)
        assert min(math.dist(a, b) for a in pts for b in pts if a != b) >= 0.5
    assert len(World(wmap, WorldConfig(robots=12, seed=3)).positions) == 12


def test_neighbours_are_range_limited_and_in_the_private_frame():
    w = World(parse(BOX), WorldConfig(robots=3, seed=1))
    n1 = {n.id: n for n in w.neighbours_of(1)}
    assert set(n1) == {2}  # robot 3 is 9.9 m away
    assert n1[2].range == 1.5
    # the bearing is in robot 1's private frame: rotate back to check
    world_bearing = w.frames[1].angle_to_world(n1[2].bearing)
    assert math.isclose(math.cos(world_bearing), 1.0, abs_tol=1e-12)


def test_radio_relays_only_within_range():
    w = World(parse(BOX), WorldConfig(robots=3, seed=1))
    msg = lambda s, r: RadioMessage(s, r, 0, -1, 1, 0, 0.0, 0.0, 0.0)
    replies = {
        1: reply(w, 1, w.positions[1], [msg(1, 2), msg(1, 3)]),
        2: reply(w, 2, w.positions[2]),
        3: reply(w, 3, w.positions[3]),
    }
    w.advance(replies)
    assert [m.sender for m in w.inbox(2)] == [1]
    assert w.inbox(3) == []
    assert w.radio_sent == 2 and w.radio_delivered == 1


def test_moves_through_obstacles_or_too_far_are_refused():
    text = BOX.replace("start: [[1,1],[2.5,1],[8,8]]", "start: [[3.5,5],[1,1],[8,8]]")
    w = World(parse(text), WorldConfig(robots=3, seed=2))
    w.advance({1: reply(w, 1, (4.5, 5.0)), 2: reply(w, 2, (5.0, 1.0)), 3: reply(w, 3, (8.5, 8))})
    assert w.positions[1] == (3.5, 5) and not w.moved[1]   # into the obstacle
    assert w.positions[2] == (1, 1) and not w.moved[2]     # 4 m in one step
    assert math.dist(w.positions[3], (8.5, 8)) < 1e-12 and w.moved[3]


def test_sensing_reports_the_robots_own_grid_with_free_and_reachable():
    text = BOX.replace("start: [[1,1],[2.5,1],[8,8]]", "start: [[3.5,5],[1,1],[8,8]]")
    w = World(parse(text), WorldConfig(robots=3, seed=2, frames="shared"))
    w.grids[1] = Grid(0.0, 3.5, 5.0, 1.0)
    sensed = {s.label: s for s in w.sense(1)}     # labels of the robot's grid
    assert len(sensed) == 7
    assert not sensed[(1, 0)].free                # (4.5, 5): inside the obstacle
    assert sensed[(-1, 0)].free and sensed[(-1, 0)].reachable   # (2.5, 5)
    assert sensed[(0, 0)].reachable               # where it stands


def test_radio_graph_by_cells_equals_all_pairs_and_follows_moves():
    wmap = parse(BOX.replace("start: [[1,1],[2.5,1],[8,8]]\n", ""))
    rng = np.random.default_rng(3)
    w = World(wmap, WorldConfig(robots=30, seed=1))
    for _ in range(3):
        for i in w.robot_ids:              # scatter the robots anywhere, cells and all
            w.positions[i] = (float(rng.uniform(-1, 11)), float(rng.uniform(-1, 11)))
        w._radio_graph = None
        for i in w.robot_ids:
            p = w.positions[i]
            want = [j for j in w.robot_ids if j != i
                    and math.dist(p, w.positions[j]) <= wmap.comm_range]
            got = w.neighbours_of(i)
            assert [n.id for n in got] == want
            for n in got:
                assert n.range == math.dist(p, w.positions[n.id])
    w.mark_lost(5)
    assert all(5 not in [n.id for n in w.neighbours_of(i)] for i in w.live)


def test_sensing_from_the_cache_equals_sensing_afresh():
    wmap = parse(BOX)
    w = World(wmap, WorldConfig(robots=3, seed=2))
    w.grids[1] = Grid(0.3, 0.2, 0.1, 1.0)
    first = w.sense(1)
    where = w._sensed_now[1][1]                              # the vertices, world frame
    assert w.sense(1) == first                               # from the cache
    g = w._world_grid(1)
    assert first == w._sense_fresh(g, w.positions[1])     # the same as afresh
    w.grids[1] = Grid(0.5, 0.2, 0.1, 1.0)                    # another grid: sensed anew
    assert w.sense(1) == w._sense_fresh(w._world_grid(1), w.positions[1])
    assert w._sensed_now[1][1] != where


def test_a_move_is_allowed_as_sensing_found_its_segment():
    """The world reads a move's segment check from what the robot sensed from where it
    stands; a target it did not sense is checked afresh. Both agree with segment_in_w."""
    from trigrid_world.world import segment_in_w

    w = World(parse(BOX), WorldConfig(robots=3, seed=2))
    rng = np.random.default_rng(4)
    seen, behind = set(), 0
    for _ in range(40):
        p = (float(rng.uniform(2.5, 7.5)), float(rng.uniform(2.5, 7.5)))
        w.positions[1] = p
        w.grids[1] = Grid(float(rng.uniform(0, math.pi)), *w.frames[1].from_world(p), 1.0)
        for v in w.sense(1):
            t = w.frames[1].to_world(w.grids[1].vertex(v.label))
            want = segment_in_w(w.wmap.free, p, t)
            assert w._move_in_w(1, p, t) == want == v.reachable
            seen.add(want)
            if v.free and not v.reachable:           # behind a corner from p, not from next
                q = (t[0] + 1e-7, t[1])              # to it: what p sensed says nothing here
                assert w._move_in_w(1, q, t) == segment_in_w(w.wmap.free, q, t)
                behind += 1
        far = (p[0] + 2.5, p[1] - 0.5)              # not a sensed vertex: checked afresh
        assert w._move_in_w(1, p, far) == segment_in_w(w.wmap.free, p, far)
        moved = (p[0] + 0.1, p[1])                  # sensed from elsewhere: checked afresh
        assert w._move_in_w(1, moved, far) == segment_in_w(w.wmap.free, moved, far)
    assert seen == {True, False} and behind > 0


def test_robots_on_the_common_grid_share_what_they_sense_from_a_vertex():
    """After stage 1, what one robot sensed from a vertex serves every robot that stands
    there later (shapely's work once a vertex, not once a robot): the same vertices and
    flags as sensing afresh, and the same labels of the robot's own grid."""
    from trigrid_world import engine
    from trigrid_world.params import RunParams

    world, robots = engine.build(RunParams(robots=6, seed=1, policy="paper", max_steps=400))
    engine.drive(world, robots)
    assert world.reference is not None and len(world._sensed_shared) > 50
    compared = 0
    for i in world.live:
        g, p = world._world_grid(i), world.positions[i]
        assert world._shared_key(i, g, p) is not None
        got, fresh = world.sense(i), world._sense_fresh(g, p)
        assert got == fresh
        compared += len(got)
    assert compared > 20
    visits = sum(len(v) for v in world.visits.values())
    assert len(world._sensed_shared) < 0.8 * visits   # positions sensed by more than one robot


def test_labels_near_a_vertex_are_labels_within_in_the_same_order():
    """The world's shortcut from a robot on a vertex (the vertex plus a basis's offsets)
    lists what Grid.labels_within lists, in its order, on every grid and reach; off a vertex
    it is labels_within itself."""
    import random

    w = World(parse(BOX), WorldConfig(robots=3, seed=2))
    rnd = random.Random(3)
    for _ in range(200):
        g = Grid(rnd.uniform(-7, 7), rnd.uniform(-50, 50), rnd.uniform(-50, 50),
                 rnd.uniform(0.2, 3.0))
        reach = g.side * rnd.choice([1.0, 1.5, 3 ** 0.5, 2.0, 2.9]) + 1e-3 * g.side
        lb = (rnd.randint(-400, 400), rnd.randint(-400, 400))
        p = g.vertex(lb)
        p = (p[0] + rnd.uniform(-1e-12, 1e-12), p[1] + rnd.uniform(-1e-12, 1e-12))
        assert w._labels_near(g, p, reach) == list(g.labels_within(p, reach))
        off = (p[0] + 0.3 * g.side, p[1])
        assert w._labels_near(g, off, reach) == list(g.labels_within(off, reach))


WALLS = """name: walls
boundary: [[0,0],[12,0],[12,9],[0,9]]
obstacles:
  - [[4,4],[6,4],[6,6],[4,6]]
  - [[8,0.5],[8.1,0.5],[8.1,9],[8,9]]
  - [[1,6],[3,6],[3,6.1],[1,6.1]]
grid: {side: 1.0}
robots: {sensing_range: 1.0, comm_range: 2.0}
"""


def _distances_edge_by_edge(wmap, ref, robots):
    """T^ and its distances the plain way: one shapely check a vertex and an edge."""
    from collections import deque

    from shapely.geometry import LineString, Point

    from trigrid_agent.grid import neighbours
    from trigrid_world.world import standing_on

    free = wmap.free
    roots = [lb for lb in (standing_on(ref, p) for p in robots)
             if lb is not None and free.covers(Point(ref.vertex(lb)))]
    seen = dict.fromkeys(roots, 0)
    queue = deque(seen)
    while queue:
        u = queue.popleft()
        for w in neighbours(u):
            if w not in seen and free.covers(Point(ref.vertex(w))) and free.covers(
                    LineString([ref.vertex(u), ref.vertex(w)])):
                seen[w] = seen[u] + 1
                queue.append(w)
    return seen


def test_t_hat_by_levels_equals_t_hat_edge_by_edge():
    """vertex_distances checks a level's vertices and edges in one shapely call each, on
    numpy's coordinates; the set, every distance and the order are those of a search that
    checks one edge at a time, across walls thinner than a side, a gap under one, off-grid
    robots and robots off W."""
    from trigrid_world.world import vertex_distances

    wmap = parse(WALLS)
    rng = np.random.default_rng(7)
    sizes = []
    for _ in range(12):
        ref = Grid(float(rng.uniform(0, math.pi)), float(rng.uniform(0, 1)),
                   float(rng.uniform(0, 1)), 1.0)
        robots = [ref.vertex(ref.label(p)) for p in random_starts(wmap, 4, rng)]
        inside = ref.vertex(ref.label((5.0, 5.0)))        # a vertex in the square obstacle
        beyond = ref.vertex(ref.label((9.5, 4.0)))        # past the thin wall
        robots += [(2.3, 2.7), inside, beyond]             # and one off the grid
        want = _distances_edge_by_edge(wmap, ref, robots)
        got = vertex_distances(wmap, ref, robots)
        assert got == want and list(got) == list(want)  # in the order a queue reaches them
        sizes.append(len(want))
    assert max(sizes) > 60 and min(sizes) < max(sizes)   # the wall cut some teams off
    assert vertex_distances(wmap, ref, [inside]) == {}


def test_sensing_ahead_for_the_team_gives_each_robot_what_it_senses_alone():
    """engine.step senses, in one shapely call, what no cache holds for any robot: every
    observation of every step is that of a world that senses robot by robot (stage 1,
    stage 2 on new ground, robots sharing vertices), and the batches were used."""
    from trigrid_world import engine
    from trigrid_world.params import RunParams

    params = RunParams(map="office", robots=8, seed=3, policy="split", max_steps=250)
    ahead, team = engine.build(params)
    alone, team_alone = engine.build(params)
    alone.sense_ahead = lambda ids: None                 # this world senses robot by robot
    batches = []
    many = ahead._sense_world_many
    ahead._sense_world_many = lambda where: batches.append(len(where)) or many(where)
    while not ahead.done:
        got, want = engine.step(ahead, team), engine.step(alone, team_alone)
        assert got.observations == want.observations
    assert alone.done and ahead.positions == alone.positions
    assert ahead.vertices and sum(b > 1 for b in batches) > 50


def _pairwise(values, dist):
    return max((dist(a, b) for i, a in enumerate(values) for b in values[i + 1:]), default=0.0)


def test_spreads_are_the_largest_of_all_pairs():
    """world_state's theta and q spreads, taken without comparing every pair of robots."""
    from trigrid_agent.grid import heading_difference
    from trigrid_world.world import heading_spread, point_spread
    rng = np.random.default_rng(5)
    for n in (0, 1, 2, 3, 16, 17, 40, 200):
        for scale in (1.0, 1e-9):        # spread out, or all but agreed (late in stage 1)
            for _ in range(20):
                thetas = [float(t) for t in 0.3 + scale * rng.uniform(-3.0, 3.0, n)]
                pts = [(float(x), float(y)) for x, y in 5.0 + scale * rng.normal(size=(n, 2))]
                assert heading_spread(thetas) == _pairwise(thetas, heading_difference)
                assert point_spread(pts) == _pairwise(pts, math.dist)
    # collinear and coincident points: the hull is a line or a point
    line = [(float(i), 2.0 * i) for i in range(30)]
    assert point_spread(line) == _pairwise(line, math.dist)
    assert point_spread([(1.0, 1.0)] * 30) == 0.0
    assert heading_spread([0.1] * 30) == 0.0
    # the 60-degree symmetry: headings a sixth of a turn apart are one grid
    assert heading_spread([0.1 + k * math.pi / 3 for k in range(30)]) < 1e-12


def test_t_hat_as_labels_of_another_grid_is_each_vertex_standing_on_it():
    """moved_vertices maps all of T^ at once with numpy; each vertex comes out as
    standing_on() gives it one point at a time: on grids a rounding apart, turned by 60
    degrees, turned so far that the far vertices are no vertex of the new grid (None), and
    on another lattice."""
    from trigrid_world.world import moved_vertices, standing_on, vertex_distances

    wmap = parse(WALLS)
    rng = np.random.default_rng(3)
    kinds = set()
    for _ in range(10):
        ref = Grid(float(rng.uniform(0, math.pi)), float(rng.uniform(-2, 2)),
                   float(rng.uniform(-2, 2)), 1.0)
        robots = [ref.vertex(ref.label(p)) for p in random_starts(wmap, 3, rng)]
        vertices = list(vertex_distances(wmap, ref, robots))
        v = ref.vertex((int(rng.integers(-4, 4)), int(rng.integers(-4, 4))))
        for new in (Grid(ref.theta + 1e-7, ref.qx + 1e-6, ref.qy, 1.0),
                    Grid(ref.theta + math.pi / 3 * int(rng.integers(1, 6)), *v, 1.0),
                    Grid(ref.theta + 2e-3, ref.qx, ref.qy, 1.0),
                    Grid(float(rng.uniform(0, math.pi)), 0.3, 0.1, 1.0)):
            want = {standing_on(new, ref.vertex(lb)) for lb in vertices}
            assert moved_vertices(ref, vertices, new) == want
            kinds.add((None in want, len(want) > 1))
    assert kinds >= {(False, True), (True, True)}  # some mapped whole, some only in part


def advance(w, *moves):
    """One step of the world with robot i replying moves[i - 1] = (stage, grid, position)."""
    w.advance({i: StepReply((), RobotStatus(w.k, i, stage, False, g.theta, g.qx, g.qy, *p))
               for i, (stage, g, p) in enumerate(moves, start=1)})


SWEPT = Grid(0.0, 1.0, 1.0, 1.0)
SWEEP = [(x, 1.0) for x in range(1, 10)]               # robot 1's row, before the agreement
SWEPT_STARTS = [(9.0, 1.0), (2.5, 1.0 + math.sqrt(3) / 2)]


def sweep_then_agree(w) -> None:
    """Robot 1 sweeps the bottom row in stage 2 while robot 2 is still in stage 1; then
    robot 2 enters stage 2 on the same grid and the team agrees."""
    from trigrid_agent.messages import SEARCH

    for p in SWEEP:
        advance(w, (SEARCH, SWEPT, p), (CONSENSUS, SWEPT, SWEPT_STARTS[1]))
        assert w.consensus_steps is None and not w.targets
    advance(w, (SEARCH, SWEPT, SWEPT_STARTS[0]), (SEARCH, SWEPT, SWEPT_STARTS[1]))


def test_visits_before_the_team_agrees_count_and_the_bound_is_over_what_was_left():
    """Robots enter stage 2 one by one (a group cut off freezes its grid early, and the
    team takes it later): a robot that searched T^ before the last one agreed has visited
    part of it, and the bound is max(ceil(U/n), e_U) over the U vertices left then, not
    the formula for a T^ of which only the robots' own vertices are visited, which a team
    that had searched most of T^ beforehand would beat."""
    from trigrid_world.world import bound_left, vertex_distances

    wmap = parse(BOX)
    w = World(wmap, WorldConfig(robots=2, seed=0, frames="shared"))
    agreed = w.k + len(SWEEP) + 1  # the step the world scores the agreement in
    sweep_then_agree(w)
    a, starts = SWEPT, SWEPT_STARTS
    assert w.consensus_steps == agreed and w.positions == dict(enumerate(starts, 1))
    assert w.visited == {a.label(p) for p in SWEEP + starts[1:]}
    dist = vertex_distances(wmap, a, starts)
    assert (w.lower_bound, w.farthest) == bound_left(dist, w.visited, 2)
    # the formula for nothing visited but the robots' own vertices, max(ceil((|T^|-n)/n), e)
    assert w.lower_bound < max(-(-(len(dist) - 2) // 2), max(dist.values()))
    assert w.summary()["visited_at_agreement"] == len(SWEEP) + 1


def test_random_targets_are_hidden_where_no_robot_has_been_when_the_team_agrees():
    """A robot that searched before the team agreed saw no target where it went (there were
    none yet): one hidden there would be found only by a robot passing again, and the
    search could end without it. So the targets go on T^'s unvisited vertices."""
    from trigrid_world.world import vertex_set

    wmap = parse(BOX)
    a = SWEPT
    unvisited = vertex_set(wmap, a, SWEPT_STARTS) - {a.label(p) for p in SWEEP + SWEPT_STARTS}
    for count in (len(unvisited), len(unvisited) + 3):
        w = World(wmap, WorldConfig(robots=2, seed=0, frames="shared", targets=count))
        sweep_then_agree(w)
        assert w.consensus_steps is not None
        assert {a.label(t) for t in w.targets} == unvisited  # every one of them, and no other
        assert bool(w.events) == (count > len(unvisited)), w.events


def test_t_hat_follows_the_team_to_another_grid_and_scores_its_visits_again():
    """A team that takes another grid after T^ was built (a robot lost in stage 1 came back
    on a grid of a lower origin) gets T^ rebuilt on it once every live robot stands on it:
    on another lattice stage 2 starts over then, with the visits made on it already counted
    and a bound over what is left; a grid of T^'s lattice moved so far that T^ changes
    keeps the consensus step; one a rounding apart changes nothing but the labels."""
    from trigrid_agent.messages import SEARCH
    from trigrid_world.world import bound_left, vertex_distances, vertex_set

    wmap = parse(BOX)
    w = World(wmap, WorldConfig(robots=2, seed=0, frames="shared"))

    def step(*moves):
        advance(w, *((SEARCH, g, p) for g, p in moves))

    a = Grid(0.0, 1.0, 1.0, 1.0)
    b = Grid(0.0, 2.5, 1.5, 1.0)          # another lattice: q is no vertex of a's
    step((a, (1.0, 1.0)), (a, (2.0, 1.0)))
    assert (w.consensus_steps, w.reference) == (1, a)
    assert w.visited == {(0, 0), (1, 0)}
    step((b, (1.5, 1.5)), (a, (2.0, 1.0)))  # robot 1 on b alone: T^ stays on a
    assert (w.consensus_steps, w.reference) == (1, a)
    step((b, (1.5, 1.5)), (b, (2.5, 1.5)))  # the whole team on b
    starts = [(1.5, 1.5), (2.5, 1.5)]
    assert (w.consensus_steps, w.reference) == (3, b)
    assert w.vertices == vertex_set(wmap, b, starts)
    # robot 1 stood on (1.5, 1.5) already at step 2: a visit of b's T^, and a first one
    assert w.visited == {b.label((1.5, 1.5)), b.label((2.5, 1.5))}
    assert w.first_visits == {1: 1, 2: 1}
    assert (w.lower_bound, w.farthest) == bound_left(vertex_distances(wmap, b, starts),
                                                     w.visited, 2)
    assert w.lower_bound == -(-(len(w.vertices) - 2) // 2)
    assert "another lattice" in w.events[3][0]
    n = len(w.vertices)

    up = 1.5 + math.sqrt(3) / 2
    step((b, (1.0, up)), (b, (3.5, 1.5)))  # both search on: visits after the agreement
    c = Grid(0.0, 2.5 - 1e-6, 1.5, 1.0)   # b moved: its vertices on x = 0 leave W
    step((c, (1.0, up)), (c, (3.5, 1.5)))
    assert (w.consensus_steps, w.reference) == (3, c)
    assert len(w.vertices) < n and w.vertices == vertex_set(wmap, c, starts)
    assert w.visited == {c.label(p) for p in ((1.5, 1.5), (2.5, 1.5), (1.0, up), (3.5, 1.5))}
    assert "T^'s lattice, moved" in w.events[5][0]
    # the bound is still over what T^ had left at the agreement, now on the moved grid
    assert (w.lower_bound, w.farthest) == bound_left(
        vertex_distances(wmap, c, starts), {c.label((1.5, 1.5)), c.label((2.5, 1.5))}, 2)

    d = Grid(0.0, 2.5 - 1e-6, 1.5 + 1e-7, 1.0)  # a rounding's worth: the same vertices
    step((d, (1.0, up)), (d, (3.5, 1.5)))
    assert (w.consensus_steps, w.reference) == (3, d)
    assert len(w.vertices) == len(vertex_set(wmap, c, starts)) and 6 not in w.events

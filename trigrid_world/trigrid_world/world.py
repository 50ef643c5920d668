"""The world model, pure: true poses, private frames, sensing, the radio, motion, coverage.

The world runs the paper's discrete clock. `observation(i)` and `inbox(i)` are what robot i
gets at the start of a step; `advance(replies)` relays what the robots sent (only to robots
within rc, possibly lossy or delayed), applies their moves (a move whose straight segment
leaves W is refused), and keeps score. Both engines, direct and ROS, call exactly these, in the
same order, which is why they produce the same run.
"""

from __future__ import annotations

import bisect
import functools
import heapq
import math
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass, field
from itertools import chain

import numpy as np
import shapely
from shapely.geometry import LineString, Point

from trigrid_agent import wire_size
from trigrid_agent.frames import Frame
from trigrid_agent.grid import (
    NEIGHBOUR_OFFSETS,
    Grid,
    Label,
    heading_difference,
    same_lattice,
)
from trigrid_agent.grid import Point as XY
from trigrid_agent.messages import (
    SEARCH,
    Neighbour,
    Observation,
    RadioMessage,
    SensedVertex,
    StepReply,
)
from trigrid_agent.robot import MODES

from .mapfile import MapError, WorldMap

FRAMES = ("private", "shared")
COVER_TOL = 1e-2  # a robot within this many sides of a vertex of T^ has visited it
# Robots on an agreed grid stand within about consensus_tolerance * diameter of its vertices,
# so sensing and move lengths allow this slack (in sides) rather than exact distances.
SLACK = 1e-3
AGREED = 1e-4  # grids (radians, sides) this close are one grid for scoring
MAX_ROBOTS = 200
SENSE_CACHE = 4096  # positions remembered per robot: bounds memory on 20,000-vertex maps
SHARED_TOL = 1e-9  # sides, radians: a robot's grid and position count as the common ones
LABEL_TOL = 0.01   # sides: a sensed point is its grid's vertex up to rounding (or a shared
                   # sensing's grid, the same lattice to SHARED_TOL however far from q)
STANDING_CACHE = 65536  # positions whose vertex of the common grid the score remembers
SHARED_CACHE = 8192  # vertices whose sensing all robots share (about 20 MiB at most)
# What a robot senses, in the world frame: (x, y, free, reachable) per vertex; and the key it
# is cached under, the robot's grid (theta, qx, qy) and position (x, y).
Sensed = tuple[tuple[float, float, bool, bool], ...]
SenseKey = tuple[float, float, float, float, float]
# ... with the grid (theta, qx, qy) it was sensed on and that grid's labels of its vertices:
# a robot on that very grid takes the labels as they are instead of snapping them again
Sensing = tuple[Sensed, tuple[float, float, float], tuple[Label, ...]]


@dataclass(frozen=True)
class WorldConfig:
    robots: int = 3
    seed: int = 0
    frames: str = "private"
    max_steps: int = 20000
    message_loss: float = 0.0
    comm_delay: int = 0
    mode: str = "search"
    patrol_steps: int = 0     # patrol: the window after first coverage; 0: 20 ceil(|T^|/n)
    targets: int = 0          # target search: this many hidden targets, random on T^

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise MapError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.patrol_steps < 0:
            raise MapError(f"patrol_steps must be positive, got {self.patrol_steps}")
        if self.targets < 0:
            raise MapError(f"targets must be 0 or more, got {self.targets}")
        if self.targets and self.mode == "patrol":
            raise MapError("targets are for a search (--mode search): a patrol never stops")
        if not 1 <= self.robots <= MAX_ROBOTS:
            raise MapError(f"robots must be between 1 and {MAX_ROBOTS}, got {self.robots}")
        if self.seed < 0:
            raise MapError(f"seed must be a non-negative integer, got {self.seed}")
        if self.frames not in FRAMES:
            raise MapError(f"frames must be one of {FRAMES}, got {self.frames!r}")
        if not 1 <= self.max_steps <= 10_000_000:
            raise MapError(f"max_steps must be between 1 and 10000000, got {self.max_steps}")
        if not 0.0 <= self.message_loss < 1.0:
            raise MapError(f"message_loss must be in [0, 1), got {self.message_loss}")
        if self.comm_delay < 0:
            raise MapError(f"comm_delay must be >= 0 steps, got {self.comm_delay}")


@dataclass(frozen=True)
class Snapshot:
    """Ground truth after a step, world frame (what WorldState carries)."""

    step: int
    robot_ids: tuple[int, ...]
    positions: tuple[XY, ...]
    stages: tuple[int, ...]
    lost: tuple[bool, ...]
    grid_theta: tuple[float, ...]
    grid_q: tuple[XY, ...]
    theta_spread: float
    q_spread: float
    vertices: int
    visited: int
    coverage: float
    first_visits: tuple[int, ...] = ()
    path_lengths: tuple[float, ...] = ()
    events: tuple[str, ...] = ()
    targets: tuple[XY, ...] = ()
    target_found_step: tuple[int, ...] = ()   # -1: not found yet
    target_found_by: tuple[int, ...] = ()     # 0: not found yet


def random_starts(wmap: WorldMap, n: int, rng: np.random.Generator) -> list[XY]:
    """n points in W whose radio graph is connected (Assumption 2.3 at k = 0).

    Each new robot is drawn uniformly in the disk of radius rc around a random earlier one,
    at least half a side from every other robot. A disk that holds the whole region (a radio
    that reaches everywhere) is the region's bounding box, drawn from directly: the same
    distribution over W, where drawing from the disk would land in W too rarely to place a
    team (12 robots on a 10-by-10 region with rc = 1,000 m: about 1 draw in 30,000).
    """
    minx, miny, maxx, maxy = wmap.free.bounds
    reach = wmap.comm_range * 0.95
    everywhere = reach >= math.hypot(maxx - minx, maxy - miny)
    free = wmap.free
    pts: list[XY] = []
    for _ in range(100_000):
        p = (float(rng.uniform(minx, maxx)), float(rng.uniform(miny, maxy)))
        if free.covers(Point(p)):
            pts.append(p)
            break
    if not pts:
        raise MapError("could not place a robot in the free space: is the region too thin?")
    sep = 0.5 * wmap.side
    tries = 0
    while len(pts) < n:
        tries += 1
        if tries > 20_000 * n:
            raise MapError(f"could not place {n} robots within comm range of each other in W: "
                           "use fewer robots, a larger region or a larger comm_range")
        if everywhere:
            p = (float(rng.uniform(minx, maxx)), float(rng.uniform(miny, maxy)))
        else:
            c = pts[int(rng.integers(len(pts)))]
            r = reach * math.sqrt(float(rng.uniform()))
            a = float(rng.uniform(0.0, 2.0 * math.pi))
            p = (c[0] + r * math.cos(a), c[1] + r * math.sin(a))
        if not free.covers(Point(p)):
            continue
        if any(math.hypot(p[0] - o[0], p[1] - o[1]) < sep for o in pts):
            continue
        pts.append(p)
    return pts


def standing_on(ref: Grid, p: XY) -> Label | None:
    """The vertex of grid `ref` a robot at p stands on (within COVER_TOL sides), if any: what
    counts as a visit, for the world's score and for anyone replaying a recorded run."""
    return ref.snap_point(p[0], p[1], COVER_TOL)


def segment_in_w(free: shapely.Geometry, p: XY, q: XY) -> bool:
    """The straight segment from p to q lies in W (`free`): a move the world allows, and an
    edge of T^ between two of its vertices."""
    return bool(free.covers(LineString([p, q])))


def vertex_set(wmap: WorldMap, ref: Grid, robots: list[XY]) -> set[Label]:
    """T^: vertices of grid `ref` in W reachable along free edges from the robots' vertices."""
    return set(vertex_distances(wmap, ref, robots))


def vertex_distances(wmap: WorldMap, ref: Grid, robots: list[XY]) -> dict[Label, int]:
    """T^ with each vertex's grid distance (steps along free edges) to the nearest robot.

    A breadth-first search from all the robots' vertices at once, so the distances come free
    with the set; one level at a time, so that shapely checks a level's edges in one call,
    on coordinates numpy works out for the whole level. An edge in W has both ends in W, so
    the edges are all it checks (20,000 vertices of the shipped maps: about 0.065 s, against
    0.15 with a vertex check as well and coordinates one vertex at a time, and 0.5 with a
    shapely call per edge; on a strip a side wide, with a level a step along it, what it was).
    The dict comes out in the order a queue would reach the vertices.
    """
    free = wmap.free
    starts = [lb for lb in (standing_on(ref, p) for p in robots) if lb is not None]
    level = _covered(free, ref, list(dict.fromkeys(starts)))
    dist = dict.fromkeys(level, 0)
    d = 0
    while level:
        d += 1
        edges = [(u, w) for u in level for da, db in NEIGHBOUR_OFFSETS
                 if (w := (u[0] + da, u[1] + db)) not in dist]
        # an edge in W has both ends in W: one check of each edge is all it takes
        labels = np.fromiter(chain.from_iterable(chain.from_iterable(edges)), np.int64,
                             4 * len(edges))
        ends = ref.vertices(labels.reshape(-1, 2)).reshape(-1, 2, 2)
        level = []
        for (_, w), free_edge in zip(edges, shapely.covers(free, shapely.linestrings(ends)),
                                     strict=True):
            if free_edge and w not in dist:
                dist[w] = d
                level.append(w)
    return dist


def _covered(free: shapely.Geometry, ref: Grid, labels: list[Label]) -> list[Label]:
    """The labels whose vertices lie in W, in order."""
    if not labels:
        return []
    pts = shapely.points(ref.vertices(np.array(labels, dtype=np.int64)))
    return [lb for lb, ok in zip(labels, shapely.covers(free, pts), strict=True) if ok]


def team_grid(grids: Sequence[Grid | None], stages: Sequence[int],
              live: Sequence[bool]) -> Grid | None:
    """The team's grid (world frame), the lowest live id's, when every live robot is in
    stage 2 on its lattice (up to AGREED): what T^ is built on; else None."""
    team = [g for g, on in zip(grids, live, strict=True) if on]
    if not team or any(st != SEARCH for st, on in zip(stages, live, strict=True) if on):
        return None
    ref = team[0]
    return ref if ref is not None and all(
        g is not None and same_lattice(ref, g, AGREED) for g in team[1:]) else None


def moved_vertices(old: Grid, vertices: Iterable[Label], new: Grid) -> set[Label | None]:
    """T^'s vertices as labels of `new` (None for one that is no vertex of it), each as
    standing_on() gives it, for all of them at once."""
    labels, on = new.snap_array(old.vertices(np.array(list(vertices), np.int64).reshape(-1, 2)),
                                COVER_TOL)
    out: set[Label | None] = set(map(tuple, labels[on].tolist()))
    return out | {None} if not on.all() else out


def regrid(reference: Grid, team: Grid) -> str | None:
    """How T^ follows the team when, after it was built, every live robot stands on one grid
    again: None if that is T^'s grid (up to rounding, any labelling); "moved" if the lattice
    is T^'s up to AGREED (the search goes on, from the same start); "new" if another lattice
    (robots that adopt one drop their maps: the search starts over)."""
    if same_lattice(reference, team, SHARED_TOL):
        return None
    return "moved" if same_lattice(reference, team, AGREED) else "new"


def bound_left(dist: dict[Label, int], visited: Collection[Label], robots: int
               ) -> tuple[int, int]:
    """(lower bound, e) for a team that agreed on T^ with part of it visited already:
    max(ceil(U / n), e_U) over the U vertices still unvisited, e_U the farthest of them.
    The world's bound: robots that entered stage 2 before the last did searched T^
    already (a few steps early in most runs, scores of steps when a few robots froze a
    lattice of their own), and so had a team that moved to another lattice. For a T^ of
    which only the robots' n own vertices are visited it is max(ceil((|T^| - n) / n), e)."""
    left = [d for lb, d in dist.items() if lb not in visited]
    far = max(left, default=0)
    return max(-(-len(left) // robots), far), far


def lb_ratio(search_steps: int | None, bound: int | None) -> float | None:
    """search_steps / lower_bound; None while either is unknown or the bound is 0."""
    if search_steps is None or not bound:
        return None
    return round(search_steps / bound, 4)


PAIRWISE = 16  # up to this many grids, the spreads are taken over all pairs


def heading_spread(thetas: list[float]) -> float:
    """The largest heading_difference of any two headings, in O(n log n) rather than over all
    n(n-1)/2 pairs (world_state reports it every step; 4,950 pairs at 100 robots).

    On the circle of 6*theta the heading farthest from one is the one nearest its antipode:
    after sorting, only the two headings either side of each antipode are compared.
    """
    n = len(thetas)
    if n <= PAIRWISE:
        return max((heading_difference(thetas[a], thetas[b])
                    for a in range(n) for b in range(a + 1, n)), default=0.0)
    tau = 2.0 * math.pi
    phi = [(6.0 * t) % tau for t in thetas]
    order = sorted(range(n), key=phi.__getitem__)
    phis = [phi[i] for i in order]
    best = 0.0
    for i, p in zip(order, phis, strict=True):
        at = bisect.bisect_left(phis, (p + math.pi) % tau)
        for j in (order[(at - 1) % n], order[at % n]):
            a, b = min(i, j), max(i, j)    # as the pairs are taken in order: a - b rounds
            best = max(best, heading_difference(thetas[a], thetas[b]))
    return best


def point_spread(points: list[XY]) -> float:
    """The largest distance between two of the points: the farthest pair are corners of
    their convex hull, so only the hull's corners are compared (O(n log n))."""
    if len(points) > PAIRWISE:
        hull = shapely.convex_hull(shapely.multipoints(points))
        ring = hull.exterior if isinstance(hull, shapely.Polygon) else hull
        points = list(dict.fromkeys(ring.coords))
    n = len(points)
    return max((math.hypot(points[a][0] - points[b][0], points[a][1] - points[b][1])
                for a in range(n) for b in range(a + 1, n)), default=0.0)


def _labels_of(g: Grid, world: Sensed) -> list[Label]:
    """The labels in g of sensed vertices (world frame): robot i's grid in its own frame has
    the same labels, so they reach the robot without a change of frame."""
    labels = g.snap([v[0] for v in world], [v[1] for v in world], LABEL_TOL)
    if None in labels:
        raise RuntimeError("a sensed vertex is no vertex of the grid it was sensed on")
    return labels  # type: ignore[return-value]


def _moved(g: Grid, world: Sensed, labels: tuple[Label, ...]) -> list[Label]:
    """_labels_of(g, world) for a sensing labelled on a grid of g's lattice with g's basis
    (a shared sensing): the labels differ by one offset, read off the first vertex."""
    if not world:
        return []
    first = g.snap_point(world[0][0], world[0][1], LABEL_TOL)
    if first is None:
        raise RuntimeError("a sensed vertex is no vertex of the grid it was sensed on")
    da, db = first[0] - labels[0][0], first[1] - labels[0][1]
    return [(a + da, b + db) for a, b in labels]


def _vertices(labels: Iterable[Label], world: Sensed) -> tuple[SensedVertex, ...]:
    """A sensing as the robot gets it: each vertex's label with its two flags."""
    return tuple(SensedVertex(lb[0], lb[1], v[2], v[3])
                 for lb, v in zip(labels, world, strict=True))


@dataclass
class World:
    wmap: WorldMap
    config: WorldConfig
    k: int = 0
    positions: dict[int, XY] = field(default_factory=dict)
    frames: dict[int, Frame] = field(default_factory=dict)

    def __post_init__(self) -> None:
        cfg = self.config
        rng = np.random.default_rng([cfg.seed, 0])
        self._loss_rng = np.random.default_rng([cfg.seed, 0, 1])
        self.robot_ids = list(range(1, cfg.robots + 1))
        room = self.wmap.free.area / (math.sqrt(3) / 2 * self.wmap.side ** 2)
        if cfg.robots > max(1.0, room / 2):
            raise MapError(f"{cfg.robots} robots do not fit on this map (about {room:.0f} "
                           "grid vertices): use fewer robots or a smaller grid side")
        if self.wmap.start is not None:
            if len(self.wmap.start) < cfg.robots:
                raise MapError(f"the map gives {len(self.wmap.start)} start points but "
                               f"{cfg.robots} robots were asked for: add starts or use fewer")
            starts = list(self.wmap.start[: cfg.robots])
        else:
            starts = random_starts(self.wmap, cfg.robots, rng)
        for i, p in zip(self.robot_ids, starts, strict=True):
            self.positions[i] = p
            if cfg.frames == "private":
                # an odometry frame: origin where the robot woke up, a heading it never learns
                self.frames[i] = Frame(float(rng.uniform(0.0, 2.0 * math.pi)), p[0], p[1])
            else:
                self.frames[i] = Frame(0.0, 0.0, 0.0)
        self.live: set[int] = set(self.robot_ids)
        self.lost_at: dict[int, int] = {}
        self.events: dict[int, list[str]] = {}     # step -> what happened then
        self.grids: dict[int, Grid] = {}          # each robot's grid, own frame, for sensing
        self.stages: dict[int, int] = {i: 0 for i in self.robot_ids}
        self.stopped: dict[int, bool] = {i: False for i in self.robot_ids}
        self.moved: dict[int, bool] = {i: False for i in self.robot_ids}
        self.trajectory: dict[int, list[XY]] = {i: [self.positions[i]] for i in self.robot_ids}
        self.path_length: dict[int, float] = {i: 0.0 for i in self.robot_ids}
        self._mail: dict[int, dict[int, list[RadioMessage]]] = {}
        self.radio_sent = 0
        self.radio_delivered = 0
        self.radio_bytes = 0                      # serialized outboxes (RadioBatch), all steps
        self.radio_map_bytes = 0                  # of them: what map fragments added
        self.robot_steps = 0                      # replies: one outbox each
        self.consensus_steps: int | None = None
        self.complete_step: int | None = None
        self.reference: Grid | None = None        # the common grid, world frame
        self.vertices: set[Label] = set()         # T^
        self.farthest = 0                         # e: grid steps from the team to T^'s far end
        self.lower_bound: int | None = None       # no search can take fewer steps
        self.visited_at_agreement: int | None = None  # vertices of T^ visited by then
        self.search_starts: list[Label] = []      # the live robots' vertices of T^ then
        self._starts: list[XY] = []               # ... and where they stood
        self._regrid_due = False                  # a grid, stage or the live set changed
        self._dist: dict[Label, int] = {}         # T^'s grid distances from _starts
        self._rebound = False                     # T^ came anew with visits in it
        self._hide_due = False                    # random targets, once T^'s visits are in
        self.visited: set[Label] = set()
        self.visits: dict[int, set[Label]] = {i: set() for i in self.robot_ids}
        self.first_visits: dict[int, int] = {i: 0 for i in self.robot_ids}
        # every stage-2 visit, by where (world frame), for scoring again on a new T^: each
        # robot's last step at each place, and the first (step, robot) at each place
        self._stood: dict[int, dict[XY, int]] = {i: {} for i in self.robot_ids}
        self._first_at: dict[XY, tuple[int, int]] = {}
        self._pending_visits: list[tuple[int, XY, int]] = []   # robot, where, at step
        self._standing: dict[XY, Label | None] = {}  # standing_on(reference, p), by p
        # patrol: each vertex's last visit by any robot, their sum (for the mean idleness)
        # and a heap of (last visit, vertex) with stale entries skipped (for the worst)
        self.last_visit: dict[Label, int] = {}
        self._last_sum = 0
        self._oldest: list[tuple[int, Label]] = []
        self.patrol_end: int | None = None
        self._idle_sum = 0.0
        self._idle_worst = 0
        self._idle_steps = 0
        self._stopped_run = 0
        # target search: the hidden targets (the map's now, random ones once T^ is known),
        # (step, robot) of each find, and how many finds each robot says it knows of
        self.targets: list[XY] = list(self.wmap.targets)
        self.found: list[tuple[int, int] | None] = [None] * len(self.targets)
        self.targets_known: dict[int, int] = {i: 0 for i in self.robot_ids}
        self.targets_known_step: int | None = None
        # Caches, all exact: a step asks for each robot's neighbours twice (observation,
        # relay); a robot on an agreed grid senses the same few vertices from the same
        # position again and again; the same segment is checked against W again and again.
        self._radio_graph: dict[int, tuple[Neighbour, ...]] | None = None
        self._sensed: dict[int, tuple[tuple[float, float, float], dict]] = {}  # grid, by key
        # ... and robots on the common grid from the same vertex: its label and the grid's turn
        self._sensed_shared: dict[tuple[Label, int], Sensing] = {}
        self._turns: dict[int, tuple[tuple[float, float, float], int | None]] = {}
        self._offsets: dict[tuple[float, float, float], list[Label]] = {}  # per basis, reach
        self._segment_ok: dict[tuple[XY, XY], bool] = {}
        self._world_grids: dict[int, tuple[Grid, Grid]] = {}  # robot's grid -> in the world
        # what each robot sensed this step, in the world frame: its move is to one of them,
        # and sensing already checked that segment against W
        self._sensed_now: dict[int, tuple[XY, Sensed]] = {}
        # sensing done ahead for this step's observations, by the key sense() files it under
        self._ahead: dict[SenseKey, Sensing] = {}
        # ... and what it found of each robot's grid, position and shared key (False: not
        # worked out), until the robot's sense() this step takes it
        self._where: dict[int, tuple[tuple[Grid, XY, SenseKey] | None,
                                     tuple[Label, int] | None | bool]] = {}
        self.done = False
        self.end_reason = ""

    # ---------------------------------------------------------- what robots get
    @functools.cached_property
    def sensing_reach(self) -> float:
        """How far a robot senses, and so how far it may move: rs, but always its six
        neighbours (a side), with SLACK sides for rounding (read for every robot and step)."""
        return max(self.wmap.sensing_range, self.wmap.side) + SLACK * self.wmap.side

    def _world_grid(self, i: int) -> Grid | None:
        """Robot i's grid in the world frame; the same object while its grid is (a grid
        changes only in stage 1 and when a robot adopts another)."""
        g = self.grids.get(i)
        if g is None:
            return None
        last = self._world_grids.get(i)
        if last is not None and last[0] is g:
            return last[1]
        f = self.frames[i]
        qx, qy = f.to_world(g.q)
        world = Grid(f.angle_to_world(g.theta), qx, qy, g.side)
        self._world_grids[i] = (g, world)
        return world

    def neighbours_of(self, i: int) -> list[Neighbour]:
        return list(self._neighbours(i))

    def _neighbours(self, i: int) -> tuple[Neighbour, ...]:
        if self._radio_graph is None:
            self._radio_graph = self._build_radio_graph()
        return self._radio_graph.get(i, ())

    def _build_radio_graph(self) -> dict[int, tuple[Neighbour, ...]]:
        """Every live robot's neighbours within rc, in id order: O(n) expected, not O(n^2),
        by bucketing positions into square cells of side rc (a pair within rc is in the
        same or an adjacent cell)."""
        rc = self.wmap.comm_range
        reach = rc * (1 + 1e-12)
        cell = reach if reach > 0 else 1.0
        buckets: dict[tuple[int, int], list[int]] = {}
        live = sorted(self.live)
        positions = self.positions
        floor, hypot, atan2, two_pi = math.floor, math.hypot, math.atan2, 2 * math.pi
        eps = 1e-9 * self.wmap.side
        for j in live:
            q = positions[j]
            buckets.setdefault((floor(q[0] / cell), floor(q[1] / cell)), []).append(j)
        out: dict[int, tuple[Neighbour, ...]] = {}
        blocks: dict[tuple[int, int], list[int]] = {}  # a cell's robots and its neighbours'
        for i in live:
            p = positions[i]
            f = self.frames[i]
            c = (floor(p[0] / cell), floor(p[1] / cell))
            near = blocks.get(c)
            if near is None:
                near = blocks[c] = []
                for dx in (-1, 0, 1):
                    for dy in (-1, 0, 1):
                        near += buckets.get((c[0] + dx, c[1] + dy), ())
                near.sort()
            found = []
            for j in near:
                if j == i:
                    continue
                q = positions[j]
                d = hypot(q[0] - p[0], q[1] - p[1])
                if d <= reach:
                    valid = d > eps
                    b = f.angle_from_world(atan2(q[1] - p[1], q[0] - p[0]) if valid else 0.0)
                    found.append(Neighbour(j, d, (b + math.pi) % two_pi - math.pi, valid))
            out[i] = tuple(found)
        return out

    def _sensing(self, i: int) -> tuple[Grid, XY, SenseKey] | None:
        """Robot i's grid (world frame), position, and the key its sensing is cached under;
        None before it has a grid."""
        g = self._world_grid(i)
        if g is None:
            return None
        p = self.positions[i]
        return g, p, (g.theta, g.qx, g.qy, p[0], p[1])

    def sense(self, i: int) -> list[SensedVertex]:
        """Vertices of robot i's current grid within rs (and always its six neighbours)."""
        return list(self._sense(i)[0])

    def _sense(self, i: int) -> tuple[tuple[SensedVertex, ...], SenseKey | None]:
        """sense(), as the cached tuple itself, with the key it is cached under: one key,
        one sensing (None before the robot has a grid)."""
        ahead = self._where.pop(i, None)
        where, shared = ahead if ahead is not None else (self._sensing(i), False)
        if where is None:
            return (), None
        g, p, key = where
        grid_key, seen = self._sensed.get(i, (None, {}))
        if grid_key != key[:3]:
            seen = {}                    # another grid: what was sensed on the old one is void
            self._sensed[i] = (key[:3], seen)
        if key not in seen:
            if len(seen) >= SENSE_CACHE:
                seen.clear()
            if shared is False:
                shared = self._shared_key(i, g, p)
            if shared is None:
                got = self._sensed_ahead(key, g, p)
            elif (got := self._sensed_shared.get(shared)) is None:
                if len(self._sensed_shared) >= SHARED_CACHE:
                    self._sensed_shared.clear()
                got = self._sensed_shared[shared] = self._sensed_ahead(key, g, p)
            world, on, labels = got
            if on != key[:3]:
                # shared from another grid: the same lattice, turned alike (the shared key
                # holds the turn), so its labels are ours moved by one offset
                labels = _moved(g, world, labels) if shared is not None else _labels_of(g, world)
            seen[key] = (_vertices(labels, world), world)
        local, world = seen[key]
        self._sensed_now[i] = (p, world)
        return local, key

    def _sensed_ahead(self, key: SenseKey, g: Grid, p: XY) -> Sensing:
        got = self._ahead.pop(key, None)
        return self._sense_world_many([(g, p)])[0] if got is None else got

    def sense_ahead(self, ids: list[int]) -> None:
        """Sense, for robots `ids`, what sense() will find in none of its caches, in one
        shapely call for all of them: on a large map most of a step's sensing is new ground,
        and a call per robot costs more in shapely's and numpy's overhead than in checks."""
        todo: dict[SenseKey, tuple[Grid, XY]] = {}
        shared_todo: set[tuple[Label, int]] = set()
        self._where = {}
        for i in ids:
            where = self._sensing(i)
            if where is None:
                self._where[i] = (None, None)
                continue
            g, p, key = where
            if key in self._sensed.get(i, (None, {}))[1]:
                self._where[i] = (where, False)
                continue                 # the key holds the grid: another grid's are others
            shared = self._shared_key(i, g, p)
            self._where[i] = (where, shared)
            if shared is not None:
                if shared in self._sensed_shared or shared in shared_todo:
                    continue
                shared_todo.add(shared)
            todo.setdefault(key, (g, p))
        self._ahead = {}
        if len(todo) > 1:
            self._ahead = dict(zip(todo, self._sense_world_many(list(todo.values())),
                                   strict=True))

    def _sense_fresh(self, g: Grid, p: XY) -> list[SensedVertex]:
        """Sensing with no cache, shared or own: what the tests hold the caches to."""
        world = self._sense_world(g, p)
        return list(_vertices(_labels_of(g, world), world))

    def _shared_key(self, i: int, g: Grid, p: XY) -> tuple[Label, int] | None:
        """Robots on the common grid sense the same from the same vertex: its label and the
        grid's turn against the common one (which orders the vertices), for a stage-2 robot
        standing on a vertex of it; None otherwise (stage 1, another grid, off a vertex)."""
        ref = self.reference
        if ref is None or self.stages[i] != SEARCH:
            return None
        grid_key = (g.theta, g.qx, g.qy)
        turn = self._turns.get(i)
        if turn is None or turn[0] != grid_key:
            k = round((g.theta - ref.theta) / (math.pi / 3)) % 6
            turn = self._turns[i] = (grid_key, k if same_lattice(ref, g, SHARED_TOL) else None)
        lb = ref.snap_point(p[0], p[1], SHARED_TOL)
        return None if turn[1] is None or lb is None else (lb, turn[1])

    def _labels_near(self, g: Grid, p: XY, reach: float) -> list[Label]:
        """g.labels_within(p, reach), in its order; from a robot on a vertex, the vertex's
        label plus the offsets within reach of a vertex (the same for every vertex of a
        basis: reach has a margin of SLACK sides, far more than any rounding)."""
        here = g.snap_point(p[0], p[1], SHARED_TOL)
        if here is None:
            return list(g.labels_within(p, reach))
        key = (g.theta, g.side, reach)
        offsets = self._offsets.get(key)
        if offsets is None:
            if len(self._offsets) > 64:
                self._offsets.clear()
            offsets = self._offsets[key] = list(g.labels_within(g.vertex((0, 0)), reach))
        a, b = here
        return [(a + da, b + db) for da, db in offsets]

    def _sense_world(self, g: Grid, p: XY) -> Sensed:
        """The vertices of g within rs of p (world frame), each free or not and reachable
        from p along a straight segment in W or not: shapely's part of sensing."""
        return self._sense_world_many([(g, p)])[0][0]

    def _sense_world_many(self, where: list[tuple[Grid, XY]]) -> list[Sensing]:
        """_sense_world of several (grid, position) pairs, in one shapely call per check,
        each with its grid and labels."""
        reach = self.sensing_reach
        labels = [self._labels_near(g, p, reach) for g, p in where]
        pts = np.array([g.vertex(lb) for (g, _), lbs in zip(where, labels, strict=True)
                        for lb in lbs]).reshape(-1, 2)
        origin = np.array([p for (_, p), lbs in zip(where, labels, strict=True)
                           for _ in lbs]).reshape(-1, 2)
        free = shapely.covers(self.wmap.free, shapely.points(pts))
        segs = shapely.linestrings(np.stack([origin, pts], axis=1))
        same = np.hypot(pts[:, 0] - origin[:, 0], pts[:, 1] - origin[:, 1]) < 1e-12
        reachable = free & (same | shapely.covers(self.wmap.free, segs))
        rows = [(v[0], v[1], bool(fr), bool(rc)) for v, fr, rc in
                zip(pts.tolist(), free.tolist(), reachable.tolist(), strict=True)]
        out: list[Sensing] = []
        at = 0
        for (g, _), lbs in zip(where, labels, strict=True):
            out.append((tuple(rows[at:at + len(lbs)]), (g.theta, g.qx, g.qy), tuple(lbs)))
            at += len(lbs)
        return out

    def _targets_near(self, i: int) -> list[int]:
        """The targets robot i detects: it is in stage 2 and they are within rs."""
        if not self.targets or self.stages[i] != SEARCH:
            return []
        p = self.positions[i]
        reach = self.wmap.sensing_range + SLACK * self.wmap.side
        return [t for t, q in enumerate(self.targets) if math.dist(p, q) <= reach]

    def observation(self, i: int) -> Observation:
        f = self.frames[i]
        x, y = f.from_world(self.positions[i])
        sensed, key = self._sense(i)
        near = self._targets_near(i) if self.targets else ()
        return Observation(
            step=self.k,
            robot_id=i,
            x=x,
            y=y,
            moved=self.moved[i],
            neighbours=self._neighbours(i),
            sensed=sensed,
            finished=self.done,
            targets=tuple(f.from_world(self.targets[t]) for t in near) if near else (),
            sensed_key=key,
        )

    def inbox(self, i: int) -> list[RadioMessage]:
        return list(self._mail.get(self.k, {}).get(i, []))

    # ------------------------------------------------------------- a step
    def advance(self, replies: dict[int, StepReply]) -> None:
        if self.done:
            raise RuntimeError("the run is over")
        missing = self.live - set(replies)
        if missing:
            raise RuntimeError(f"no reply from robots {sorted(missing)} at step {self.k}")
        self._mail.pop(self.k, None)
        self._where = {}                  # robots move: positions sensed ahead are past
        self._relay(replies)
        for i in sorted(self.live):
            self._apply(i, replies[i])
        self._radio_graph = None          # robots moved
        self.k += 1
        self._score()

    def _relay(self, replies: dict[int, StepReply]) -> None:
        due = self.k + 1 + self.config.comm_delay
        loss = self.config.message_loss
        for i in sorted(self.live):
            r = replies[i]
            total, map_bytes = r.wire if r.wire is not None else wire_size.batch_sizes(r.outbox)
            self.radio_bytes += total
            self.radio_map_bytes += map_bytes
            self.robot_steps += 1
            if not r.outbox:
                continue
            near = {n.id for n in self._neighbours(i) if n.bearing_valid}
            for m in r.outbox:
                if m.sender != i:
                    raise RuntimeError(f"robot {i} sent a message as robot {m.sender}")
                self.radio_sent += 1
                if m.receiver not in near:
                    continue  # out of range or co-located: the radio does not carry it
                if loss > 0.0 and float(self._loss_rng.uniform()) < loss:
                    continue
                self._mail.setdefault(due, {}).setdefault(m.receiver, []).append(m)
                self.radio_delivered += 1

    def _apply(self, i: int, reply: StepReply) -> None:
        status = reply.status  # its move: where it goes (x, y), the grid it senses next
        if status.robot_id != i or status.step != self.k:
            raise RuntimeError(f"robot {i} replied for robot {status.robot_id} step "
                               f"{status.step}")
        g = self.grids.get(i)
        if g is None or (g.theta, g.qx, g.qy) != (status.theta, status.qx, status.qy):
            self.grids[i] = Grid(status.theta, status.qx, status.qy, self.wmap.side)
            self._regrid_due = True
        if self.stages[i] != status.stage:
            self.stages[i] = status.stage
            self._regrid_due = True
        self.stopped[i] = status.stopped
        self.targets_known[i] = status.targets_known
        p = self.positions[i]
        t = self.frames[i].to_world((status.x, status.y))
        d = math.hypot(t[0] - p[0], t[1] - p[1])
        ok = (
            1e-12 < d <= self.sensing_reach
            and self._move_in_w(i, p, t)
        )
        if ok:
            self.positions[i] = t
            self.path_length[i] += d
        self.moved[i] = ok
        self.trajectory[i].append(self.positions[i])
        if status.stage == SEARCH:
            self._pending_visits.append((i, self.positions[i], self.k + 1))

    def _move_in_w(self, i: int, p: XY, t: XY) -> bool:
        """segment_in_w(p, t) for robot i's move: read from what it sensed from p when t is
        one of those vertices (up to the rounding of its frame), checked otherwise."""
        now = self._sensed_now.get(i)
        if now is not None and now[0] == p:
            tol = 1e-9 * self.wmap.side
            for x, y, _, reachable in now[1]:
                if abs(x - t[0]) <= tol and abs(y - t[1]) <= tol:
                    return reachable
        return self._segment_in_w(p, t)

    def _segment_in_w(self, p: XY, t: XY) -> bool:
        key = (p, t)
        ok = self._segment_ok.get(key)
        if ok is None:
            if len(self._segment_ok) > 1_000_000:
                self._segment_ok.clear()
            ok = self._segment_ok[key] = segment_in_w(self.wmap.free, p, t)
        return ok

    def _score(self) -> None:
        if self.consensus_steps is None and self._agreed():
            self.consensus_steps = self.k
            self._build_vertex_set()
            # Robots enter stage 2 one by one, and robots cut off in stage 1 can freeze a
            # lattice of their own: the team is on one grid only once they met the rest and
            # took its grid, and the rest searched T^ meanwhile. Those visits count, so the
            # bound is over what was left (bound_left).
            self._rebound = True
            self._hide_due = bool(self.config.targets and not self.wmap.targets)
        elif self._regrid_due and self.reference is not None:
            self._follow_team()
        self._regrid_due = False
        if self.reference is not None:
            standing = self._standing
            patrol = self.config.mode == "patrol"  # only a patrol asks for the oldest visit
            first_at = self._first_at
            for i, p, at in self._pending_visits:
                self._stood[i][p] = at
                if p not in first_at:
                    first_at[p] = (at, i)
                lb = standing.get(p, False)
                if lb is False:  # a robot stands where robots stood before, mostly
                    if len(standing) >= STANDING_CACHE:
                        standing.clear()
                    lb = standing[p] = standing_on(self.reference, p)
                if lb in self.vertices:
                    self.visits[i].add(lb)
                    if lb not in self.visited:
                        self.visited.add(lb)
                        self.first_visits[i] += 1
                    self._last_sum += at - self.last_visit.get(lb, 0)
                    self.last_visit[lb] = at
                    if patrol:
                        heapq.heappush(self._oldest, (at, lb))
            self._pending_visits.clear()
            if self._rebound:
                self._rebound = False
                self._bound()
            if self._hide_due:  # the first agreement: T^ is known, and what was visited
                self._hide_due = False
                self._hide_targets()
            if self.complete_step is None and self.visited >= self.vertices:
                self.complete_step = self.k
                if self.config.mode != "patrol":
                    # the step's finds first: the visit that completes T^ may find a target
                    if not (self.targets and self._score_targets()):
                        self._end("complete")
                    return
                n = max(1, len(self.live))
                window = self.config.patrol_steps or 20 * math.ceil(len(self.vertices) / n)
                self.patrol_end = self.k + window
            elif self.patrol_end is not None:
                self._patrol_score()
                if self.k >= self.patrol_end:
                    self._end(f"patrol window of {self.patrol_end - self.complete_step} "
                              "steps done")
                    return
        if self.targets and self._score_targets():
            return
        if self.live and all(self.stopped[i] for i in self.live):
            self._stopped_run += 1
        else:
            self._stopped_run = 0
        if self._stopped_run > 2 + self.config.comm_delay:
            if self.targets and all(self.found):
                unaware = sorted(i for i in self.live if self.targets_known[i] < len(self.targets))
                self._end(f"all robots stopped: all {len(self.targets)} targets found, but "
                          f"robots {unaware} never heard of every find")
            else:
                self._end("all robots stopped before the search was complete")
        elif not self.live:
            self._end("every robot was lost")
        elif self.k >= self.config.max_steps:
            self._end(f"max_steps ({self.config.max_steps}) reached")

    def _score_targets(self) -> bool:
        """Record new finds (lower id first); end the run once every live robot knows all."""
        for i in sorted(self.live):
            for t in self._targets_near(i):
                if self.found[t] is None:
                    self.found[t] = (self.k, i)
        everyone = all(self.targets_known[i] >= len(self.targets) for i in self.live)
        if self.live and all(self.found) and everyone:
            self.targets_known_step = self.k
            self._end(f"all {len(self.targets)} targets found and known to every robot")
            return True
        return False

    def _patrol_score(self) -> None:
        """Idleness now: per vertex, steps since any robot last visited it."""
        n = len(self.vertices)
        self._idle_sum += self.k - self._last_sum / n     # mean over the vertices
        while self._oldest and self.last_visit[self._oldest[0][1]] != self._oldest[0][0]:
            heapq.heappop(self._oldest)                    # a vertex visited again since
        self._idle_worst = max(self._idle_worst, self.k - self._oldest[0][0])
        self._idle_steps += 1

    def idleness(self) -> dict[str, float | None]:
        """Average and worst idleness over the patrol window, raw and per |T^|/n."""
        if self.config.mode != "patrol":
            return {}
        keys = ("idleness_average", "idleness_worst", "idleness_average_norm",
                "idleness_worst_norm")
        if not self._idle_steps:
            return dict.fromkeys(keys) | {"patrol_steps": 0}
        avg = self._idle_sum / self._idle_steps
        unit = len(self.vertices) / max(1, self.config.robots)
        return {"idleness_average": round(avg, 6), "idleness_worst": self._idle_worst,
                "idleness_average_norm": round(avg / unit, 6),
                "idleness_worst_norm": round(self._idle_worst / unit, 6),
                "patrol_steps": self._idle_steps}

    def _agreed(self) -> bool:
        """Stage 1 is over: every live robot is in stage 2, all on one grid."""
        return self._team_grid() is not None

    def _team_grid(self) -> Grid | None:
        ids = sorted(self.live)
        return team_grid([self._world_grid(i) for i in ids], [self.stages[i] for i in ids],
                         [True] * len(ids))

    def _end(self, reason: str) -> None:
        self.done = True
        self.end_reason = reason

    def _build_vertex_set(self) -> None:
        """T^: vertices of the common grid in W reachable along free edges from the robots."""
        self._starts = [self.positions[i] for i in sorted(self.live)]
        ref = self._world_grid(min(self.live))
        assert ref is not None
        self._set_vertices(ref)

    def _hide_targets(self) -> None:
        """Random targets, on vertices of T^ no robot has visited when the team agrees (once
        the visits of the agreement step are in), drawn from the seed; the unvisited part of
        T^ bounds how many fit. Robots that searched before the agreement (robots enter
        stage 2 one by one) saw nothing where they went: a target hidden there afterwards
        would be found only by a robot passing again, and the search ended without it."""
        assert self.reference is not None
        rng = np.random.default_rng([self.config.seed, 0, 2])
        pool = sorted(self.vertices - self.visited)
        picks = rng.choice(len(pool), size=min(self.config.targets, len(pool)), replace=False)
        self.targets = [self.reference.vertex(pool[int(j)]) for j in sorted(picks)]
        self.found = [None] * len(self.targets)
        if len(self.targets) < self.config.targets:
            self.events.setdefault(self.k, []).append(
                f"{len(pool)} vertices of T^ unvisited when the team agreed: {len(pool)} "
                f"targets hidden, not {self.config.targets}")

    def _set_vertices(self, ref: Grid) -> None:
        """T^ (with each vertex's grid distance from the robots, `_dist`) and the robots'
        vertices in it, on grid `ref` from where the robots stood (_starts); its bound comes
        once the step's visits are in (`_bound`)."""
        self.reference, self._standing = ref, {}
        self._sensed_shared, self._turns = {}, {}  # both keyed on the common grid's labels
        dist = self._dist = vertex_distances(self.wmap, ref, self._starts)
        self.vertices = set(dist)
        self.search_starts = [v for v in (standing_on(ref, p) for p in self._starts)
                              if v in dist]

    def _follow_team(self) -> None:
        """The team may stand on another grid than T^'s: a robot lost before the team had
        one origin came back on a grid of a lower origin, and the team took it. T^ follows
        (robots search the grid they stand on, so a T^ on the old one might never be
        covered), every visit so far is scored again on it, and if T^'s vertices changed, its
        coverage (and a patrol's window) starts again. `inspect` replays the same rule."""
        old, new = self.reference, self._team_grid()
        if old is None or new is None or (kind := regrid(old, new)) is None:
            return
        if kind == "new":  # stage 2 starts over: the team agreed on this grid now
            self.consensus_steps = self.k
            self._starts = [self.positions[i] for i in sorted(self.live)]
            self._rebound = True  # its bound, once this step's visits are in
        before = moved_vertices(old, self.vertices, new) if kind == "moved" else None
        self._set_vertices(new)
        self._rescore()
        if kind == "moved":
            self._bound()  # what was left at the agreement, on the moved T^
        if before == self.vertices:
            return  # the same vertices under other labels (a grid a rounding apart)
        self.complete_step = self.patrol_end = None
        self._idle_sum, self._idle_worst, self._idle_steps = 0.0, 0, 0
        how = "T^'s lattice, moved" if kind == "moved" else "another lattice"
        self.events.setdefault(self.k, []).append(
            f"the team took another grid ({how}): T^ rebuilt on it, {len(self.vertices)} "
            f"vertices, {len(self.visited)} of them visited before")

    def _bound(self) -> None:
        """lower_bound and e over what T^ had left when the team agreed: the vertices stood
        on by then (the moves that led to the agreement included: a visit's step is the step
        the robot arrived, the one its arrival is scored in) are visited."""
        assert self.reference is not None and self.consensus_steps is not None
        ref, vertices, upto = self.reference, self.vertices, self.consensus_steps
        visited = {lb for p, (at, _) in self._first_at.items()
                   if at <= upto and (lb := standing_on(ref, p)) in vertices}
        self.lower_bound, self.farthest = bound_left(self._dist, visited, len(self._starts))
        self.visited_at_agreement = len(visited)

    def _rescore(self) -> None:
        """Every stage-2 visit so far, scored again on the new T^."""
        ref, vertices = self.reference, self.vertices
        assert ref is not None
        on = {p: lb for p in self._first_at if (lb := standing_on(ref, p)) in vertices}
        first: dict[Label, tuple[int, int]] = {}
        for p, lb in on.items():
            first[lb] = min(first.get(lb, self._first_at[p]), self._first_at[p])
        self.visited = set(first)
        self.first_visits = dict.fromkeys(self.robot_ids, 0)
        for _, i in first.values():
            self.first_visits[i] += 1
        self.last_visit = {}
        for i, stood in self._stood.items():
            self.visits[i] = {on[p] for p in stood if p in on}
            for p, at in stood.items():
                if p in on:
                    lb = on[p]
                    self.last_visit[lb] = max(self.last_visit.get(lb, 0), at)
        self._last_sum = sum(self.last_visit.values())
        self._oldest = sorted((at, lb) for lb, at in self.last_visit.items())  # a heap

    # ------------------------------------------------------------ robot loss
    def mark_lost(self, i: int) -> None:
        if i in self.live:
            self.live.discard(i)
            self._radio_graph = None
            self._regrid_due = True
            self.lost_at[i] = self.k
            self.events.setdefault(self.k + 1, []).append(f"robot {i} lost")

    def rejoin(self, i: int) -> None:
        if i in self.lost_at:
            self.live.add(i)
            self._radio_graph = None
            self._regrid_due = True
            del self.lost_at[i]
            self.events.setdefault(self.k + 1, []).append(f"robot {i} rejoined")

    # ----------------------------------------------------------- reporting
    def snapshot(self) -> Snapshot:
        ids = tuple(self.robot_ids)
        grids = {i: self._world_grid(i) for i in ids}
        live_grids = [g for i, g in grids.items() if g is not None and i in self.live]
        tspread = heading_spread([g.theta for g in live_grids])
        qspread = point_spread([g.q for g in live_grids])
        n = len(self.vertices)
        return Snapshot(
            step=self.k,
            robot_ids=ids,
            positions=tuple(self.positions[i] for i in ids),
            stages=tuple(self.stages[i] for i in ids),
            lost=tuple(i not in self.live for i in ids),
            grid_theta=tuple((g.theta if g else 0.0) for g in grids.values()),
            grid_q=tuple((g.q if g else (0.0, 0.0)) for g in grids.values()),
            theta_spread=tspread,
            q_spread=qspread,
            vertices=n,
            visited=len(self.visited),
            coverage=(len(self.visited) / n) if n else 0.0,
            first_visits=tuple(self.first_visits[i] for i in ids),
            path_lengths=tuple(self.path_length[i] for i in ids),
            events=tuple(self.events.get(self.k, ())),
            targets=tuple(self.targets),
            target_found_step=tuple(f[0] if f else -1 for f in self.found),
            target_found_by=tuple(f[1] if f else 0 for f in self.found),
        )

    def progress(self) -> dict[str, float | int]:
        """What a progress line shows; cheap, unlike snapshot()."""
        n = len(self.vertices)
        return {"step": self.k, "stage2": sum(self.stages[i] == SEARCH for i in self.live),
                "robots": len(self.live), "coverage": round(len(self.visited) / n, 4) if n else 0.0}

    def grid_spread(self) -> float:
        """Largest heading disagreement of any live robot's grid with the common grid."""
        if self.reference is None:
            return math.nan
        return max(
            (heading_difference(g.theta, self.reference.theta)
             for i in self.live if (g := self._world_grid(i)) is not None),
            default=0.0,
        )

    def summary(self) -> dict:
        complete = self.complete_step is not None
        search = (self.complete_step - self.consensus_steps) if (
            complete and self.consensus_steps is not None) else None
        return {
            "map": self.wmap.name,
            "robots": self.config.robots,
            "seed": self.config.seed,
            "frames": self.config.frames,
            "vertices": len(self.vertices),
            "consensus_steps": self.consensus_steps,
            "search_steps": search,
            "lower_bound": self.lower_bound,
            "farthest_vertex": self.farthest if self.lower_bound is not None else None,
            "visited_at_agreement": self.visited_at_agreement,
            "lb_ratio": lb_ratio(search, self.lower_bound),
            "steps": self.k,
            "complete": complete,
            "end_reason": self.end_reason,
            "covered_vertices": len(self.visited),
            "robot_ids": list(self.robot_ids),
            "visited_vertices": [len(self.visits[i]) for i in self.robot_ids],
            "first_visits": [self.first_visits[i] for i in self.robot_ids],
            "path_lengths": [round(self.path_length[i], 9) for i in self.robot_ids],
            "lost": {str(i): k for i, k in sorted(self.lost_at.items())},
            "radio_sent": self.radio_sent,
            "radio_delivered": self.radio_delivered,
            "radio_bytes": self.radio_bytes,
            "radio_bytes_per_robot_step": (round(self.radio_bytes / self.robot_steps, 3)
                                           if self.robot_steps else 0.0),
            "radio_map_share": (round(self.radio_map_bytes / self.radio_bytes, 4)
                                if self.radio_bytes else 0.0),
            "grid_heading_spread": self.grid_spread(),
            "mode": self.config.mode,
        } | self.idleness() | self.target_summary()

    def target_summary(self) -> dict:
        """A target search's finds: where each target is (world frame), when and by whom it
        was found, and when every live robot knew all of them."""
        if not (self.targets or self.config.targets):
            return {}
        return {
            "targets": [{"x": round(p[0], 9), "y": round(p[1], 9),
                         "found_step": f[0] if f else None, "found_by": f[1] if f else None}
                        for p, f in zip(self.targets, self.found, strict=True)],
            "targets_found": sum(f is not None for f in self.found),
            "targets_known_step": self.targets_known_step,
        }

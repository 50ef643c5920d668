"""Shortest paths over a robot's own map: breadth-first search on the grid's labels.

A robot may move through every vertex it knows to be free (OPEN or VISITED). Edges are
assumed free unless the robot saw otherwise (a free neighbour whose straight edge leaves W);
a wrong guess costs nothing, since a move is only ever made to a neighbour sensed reachable,
and the plan is redone. When the known vertices do not connect the robot to an unvisited one
(maps merged from robots up to rc apart leave gaps), unknown vertices inside the known
bounding box are allowed too: the robot's sensing fills the gap as it goes.
"""

from __future__ import annotations

from collections.abc import Collection

from ..grid import NEIGHBOUR_OFFSETS, Label
from ..messages import BLOCKED, OPEN
from ..robot_map import RobotMap

Edge = tuple[Label, Label]


def _box(robot_map: RobotMap) -> tuple[int, int, int, int]:
    """The labels' bounding box grown by one: where unknown vertices may be crossed (empty
    when the map is)."""
    states = robot_map.states
    if not states:
        return 0, -1, 0, -1
    a = [lb[0] for lb in states]
    b = [lb[1] for lb in states]
    return min(a) - 1, max(a) + 1, min(b) - 1, max(b) + 1


class Cut:
    """Edges known blocked, both ways, by their first vertex: what a policy has learnt of the
    walls, kept as it grows so that no search rebuilds it (teammates' walls make it a few
    hundred edges on `apartment`)."""

    __slots__ = ("of",)

    def __init__(self, edges: Collection[Edge] = ()) -> None:
        self.of: dict[Label, set[Label]] = {}
        for u, w in edges:
            self.add(u, w)

    def add(self, u: Label, w: Label) -> None:
        self.of.setdefault(u, set()).add(w)
        self.of.setdefault(w, set()).add(u)

    def __contains__(self, edge: object) -> bool:
        u, w = edge  # type: ignore[misc]
        return w in self.of.get(u, ())


def _cut(blocked: Collection[Edge] | Cut) -> dict[Label, set[Label]]:
    """Blocked edges by their first vertex."""
    if isinstance(blocked, Cut):
        return blocked.of
    cut: dict[Label, set[Label]] = {}
    for u, w in blocked:
        cut.setdefault(u, set()).add(w)
    return cut


def _bfs(
    robot_map: RobotMap,
    sources: list[tuple[int, Label]],
    cut: dict[Label, set[Label]],
    box: tuple[int, int, int, int] | None,
    offsets: tuple[Label, ...],
    stop_at_first: bool,
    limit: int | None = None,
    nearest_of: int | None = None,
) -> tuple[dict[Label, int], dict[Label, Label], dict[Label, int], list[Label]]:
    """Breadth-first search from every (id, vertex) source at once, level by level, the one
    loop behind `search`, `territory` and `ranks`: (distance, parent, id of the nearest
    source, OPEN vertices in the order found), out to `limit` steps, or with `nearest_of`
    to the distance of the first OPEN vertex that falls to that source. Blocked edges come
    by their first vertex (`cut`); with `box`, unknown vertices inside it are passable.
    Sources enter in id order and every level keeps that order, so a vertex at equal
    distance from two sources goes to the lower id. The policies run it several times a
    robot-step, so it is written for speed, and keeps owners only where they are read
    (several sources, or `nearest_of`): split runs one-source searches over the whole map,
    and one per peer for MinPos's rank, and owners there were a tenth of a split run."""
    get = robot_map.states.get
    dist: dict[Label, int] = {}
    parent: dict[Label, Label] = {}
    owner: dict[Label, int] = {}
    found: list[Label] = []
    level: list[Label] = []
    for sid, lb in sorted(sources):
        if lb not in dist:
            dist[lb], owner[lb] = 0, sid
            level.append(lb)
    track = len(level) > 1 or nearest_of is not None
    ou = owner[level[0]] if level else 0
    # with nearest_of: how many queued vertices are that source's; at none, nothing more
    # can fall to it (a vertex goes to its parent's source), so the search may end
    ours = sum(owner[lb] == nearest_of for lb in level)
    depth = -1 if limit is None else limit
    d = 0
    while level:
        d += 1
        if d > depth >= 0:
            break
        nxt: list[Label] = []
        for u in level:
            ua, ub = u
            if track:
                ou = owner[u]
                if ou == nearest_of:
                    ours -= 1
            cu = cut.get(u)
            for da, db in offsets:
                w = (ua + da, ub + db)
                if w in dist:
                    continue
                s = get(w, 0)
                if box is not None:
                    if s == BLOCKED or not (box[0] <= w[0] <= box[1]
                                            and box[2] <= w[1] <= box[3]):
                        continue
                elif s < OPEN:
                    continue
                if cu is not None and w in cu:
                    continue
                dist[w] = d
                parent[w] = u
                if track:
                    owner[w] = ou
                if s == OPEN:
                    found.append(w)
                    if stop_at_first:
                        return dist, parent, owner, found
                    if ou == nearest_of and depth < 0:
                        depth = d                  # the rest of this level, then stop
                nxt.append(w)
                if ou == nearest_of:
                    ours += 1
            if not ours and nearest_of is not None and depth < 0:
                return dist, parent, owner, found  # none of ours left: none will be found
        level = nxt
    return dist, parent, owner, found


def search(
    robot_map: RobotMap,
    start: Label,
    blocked: Collection[Edge] | Cut = (),
    offsets: tuple[Label, ...] = NEIGHBOUR_OFFSETS,
    unknown: bool = False,
    stop_at_first: bool = True,
) -> tuple[dict[Label, int], dict[Label, Label], list[Label]]:
    """Breadth-first search from `start`: (distance, parent, OPEN vertices in order found).

    With stop_at_first the search ends at the first OPEN vertex (the nearest one); otherwise
    it runs over the whole passable part of the map. `offsets` fixes the tie order.
    """
    dist, parent, _, found = _bfs(robot_map, [(0, start)], _cut(blocked),
                                  _box(robot_map) if unknown else None, offsets, stop_at_first)
    return dist, parent, found


def path_to(parent: dict[Label, Label], start: Label, goal: Label) -> list[Label]:
    """The vertices after `start` up to and including `goal`."""
    out = [goal]
    while out[-1] != start:
        out.append(parent[out[-1]])
    out.pop()
    out.reverse()
    return out


def nearest_open(
    robot_map: RobotMap, start: Label, blocked: Collection[Edge] | Cut = (),
    offsets: tuple[Label, ...] = NEIGHBOUR_OFFSETS,
) -> list[Label] | None:
    """A shortest path to the nearest unvisited vertex the map holds; None if there is none."""
    if not robot_map.has_unvisited():
        return None
    for unknown in (False, True):
        _, parent, found = search(robot_map, start, blocked, offsets, unknown)
        if found:
            return path_to(parent, start, found[0])
    return None


def enclosed(robot_map: RobotMap, start: Label, blocked: Collection[Edge] | Cut = ()) -> bool:
    """No unvisited vertex the map holds is reachable from `start`, nor any unknown vertex:
    the ground the robot can reach is all visited, whatever the rest of the world holds.

    The search may cross unknown vertices inside the map's bounding box grown by one, so a
    way out of the box (which must step onto that outer ring, all unknown) is found too;
    what it may not cross (BLOCKED vertices, edges seen to leave W) the world holds as well.
    """
    dist, _, found = search(robot_map, start, blocked, unknown=True)
    get = robot_map.states.get
    return not found and all(get(v, 0) for v in dist)


def territory(
    robot_map: RobotMap,
    me: int,
    start: Label,
    peers: list[tuple[int, Label]],
    blocked: Collection[Edge] | Cut = (),
    offsets: tuple[Label, ...] = NEIGHBOUR_OFFSETS,
    unknown: bool = False,
) -> tuple[dict[Label, int], dict[Label, Label], list[Label]]:
    """What falls to us (id `me`, at `start`) when every vertex goes to the nearest robot,
    ties to the lower id: one breadth-first search from us and every (id, vertex) peer at
    once. Returns (distance, parent, our nearest OPEN vertices in the order found: every one
    at the least distance, where the search stops; none if nothing falls to us, found as soon
    as none of the queue is ours, so the distances then cover only part of the map). For them,
    these are what a search from us alone with the same offsets gives: each level of the
    queue is in id order, and a shortest path to a vertex that is ours crosses only vertices
    that are ours, so one search does the work of two."""
    dist, parent, owner, found = _bfs(robot_map, [(me, start), *peers], _cut(blocked),
                                      _box(robot_map) if unknown else None, offsets, False,
                                      nearest_of=me)
    return dist, parent, [v for v in found if owner[v] == me]


def ranks(
    robot_map: RobotMap,
    mine: dict[Label, int],
    me: int,
    peers: list[tuple[int, Label]],
    targets: list[Label],
    blocked: Collection[Edge] | Cut = (),
    unknown: bool = False,
) -> dict[Label, int]:
    """For each target, how many peers (id, vertex) are nearer to it than we are (`mine`: our
    distances; equal distances go to the lower id): the rank of MinPos (Bautin et al., 2012).
    One search per peer, each only as deep as our farthest target, since a peer farther than
    we are is not counted."""
    out = dict.fromkeys(targets, 0)
    if not targets:
        return out
    depth = max(mine[v] for v in targets)
    cut = _cut(blocked)
    box = _box(robot_map) if unknown else None
    for j, lb in peers:
        theirs = _bfs(robot_map, [(j, lb)], cut, box, NEIGHBOUR_OFFSETS, False, depth)[0]
        for v in targets:
            d = theirs.get(v)
            if d is not None and (d, j) < (mine[v], me):
                out[v] += 1
    return out

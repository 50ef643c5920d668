"""Shortest paths over a robot's own map: breadth-first search on the grid's labels.

A robot may move through every vertex it knows to be free (OPEN or VISITED). Edges are
assumed free unless the robot saw otherwise (a free neighbour whose straight edge leaves W);
a wrong guess costs nothing, since a move is only ever made to a neighbour sensed reachable,
and the plan is redone. When the known vertices do not connect the robot to an unvisited one
(maps merged from robots up to rc apart leave gaps), unknown vertices inside the known
bounding box are allowed too: the robot's sensing fills the gap as it goes.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Collection

from ..grid import NEIGHBOUR_OFFSETS, Label
from ..messages import BLOCKED, OPEN
from ..robot_map import RobotMap

Edge = tuple[Label, Label]


def _passable_boxed(robot_map: RobotMap) -> Callable[[Label], bool]:
    states = robot_map.states
    if not states:
        return lambda v: False
    a = [lb[0] for lb in states]
    b = [lb[1] for lb in states]
    a0, a1, b0, b1 = min(a) - 1, max(a) + 1, min(b) - 1, max(b) + 1
    return lambda v: states.get(v, 0) != BLOCKED and a0 <= v[0] <= a1 and b0 <= v[1] <= b1


def _bfs(
    robot_map: RobotMap,
    sources: list[tuple[int, Label]],
    blocked: Collection[Edge],
    offsets: tuple[Label, ...],
    unknown: bool,
    stop_at_first: bool,
) -> tuple[dict[Label, int], dict[Label, Label], dict[Label, int], list[Label]]:
    """Breadth-first search from every (id, vertex) source at once, the one loop behind
    `search` and `owners`: (distance, parent, id of the nearest source, OPEN vertices in the
    order found). Sources enter the queue in id order and every level of the queue keeps that
    order, so a vertex at equal distance from two sources goes to the lower id."""
    passable = _passable_boxed(robot_map) if unknown else None
    states = robot_map.states
    dist: dict[Label, int] = {}
    parent: dict[Label, Label] = {}
    owner: dict[Label, int] = {}
    found: list[Label] = []
    queue: deque[Label] = deque()
    for sid, lb in sorted(sources):
        if lb not in dist:
            dist[lb], owner[lb] = 0, sid
            queue.append(lb)
    while queue:
        u = queue.popleft()
        du = dist[u] + 1
        for da, db in offsets:
            w = (u[0] + da, u[1] + db)
            if w in dist or (u, w) in blocked:
                continue
            if not (passable(w) if passable else states.get(w, 0) >= OPEN):
                continue
            dist[w], parent[w], owner[w] = du, u, owner[u]
            if states.get(w, 0) == OPEN:
                found.append(w)
                if stop_at_first:
                    return dist, parent, owner, found
            queue.append(w)
    return dist, parent, owner, found


def search(
    robot_map: RobotMap,
    start: Label,
    blocked: Collection[Edge] = (),
    offsets: tuple[Label, ...] = NEIGHBOUR_OFFSETS,
    unknown: bool = False,
    stop_at_first: bool = True,
) -> tuple[dict[Label, int], dict[Label, Label], list[Label]]:
    """Breadth-first search from `start`: (distance, parent, OPEN vertices in order found).

    With stop_at_first the search ends at the first OPEN vertex (the nearest one); otherwise
    it runs over the whole passable part of the map. `offsets` fixes the tie order.
    """
    dist, parent, _, found = _bfs(robot_map, [(0, start)], blocked, offsets, unknown,
                                  stop_at_first)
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
    robot_map: RobotMap, start: Label, blocked: Collection[Edge] = (),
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


def owners(
    robot_map: RobotMap,
    sources: list[tuple[int, Label]],
    blocked: Collection[Edge] = (),
    unknown: bool = False,
) -> tuple[dict[Label, int], dict[Label, int]]:
    """Breadth-first search from several robots at once: (distance, nearest source's id).

    Equal distances go to the lower id, so every robot that holds the same map and hears the
    same peers splits the map the same way.
    """
    dist, _, owner, _ = _bfs(robot_map, sources, blocked, NEIGHBOUR_OFFSETS, unknown, False)
    return dist, owner

"""What a central planner could do with everything any robot has sensed: a second yardstick.

`omniscient` knows T^ in advance, which no search does. This planner knows only what the
team has found so far, but all of it at once and everywhere: the union of every robot's
sensing (the vertices of T^ within rs of any vertex visited), with no radio limit and no
latency, and it moves every robot. Each step it sends the robots to distinct frontier
vertices (known, not yet visited) greedily, nearest robot-vertex pair first, along shortest
paths over known vertices, and every robot takes one step. It is greedy, so it bounds from
above what a central online planner needs. What lies between it and a policy is the cost of
deciding alone with only what neighbours within rc said; what lies between it and
`omniscient` is what any team that must find the map as it walks would pay. Not a policy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from trigrid_agent.grid import Grid, Label
from trigrid_agent.policy.cycle import free_steps

Steps = Callable[[Label], list[Label]]


def sensed_sets(ref: Grid, vertices: set[Label], reach: float) -> Callable[[Label], set[Label]]:
    """The vertices of T^ a robot on v senses: those within `reach` of it
    (`World.sensing_reach`), as the world senses them."""
    pts = {v: ref.vertex(v) for v in vertices}
    # a label box that holds the disc: a label coordinate moves at most 2/sqrt(3) per side
    r = math.ceil(2 * reach / (math.sqrt(3) * ref.side)) + 1
    tol = reach + 1e-9 * ref.side

    def sensed(v: Label) -> set[Label]:
        x, y = pts[v]
        return {w for da in range(-r, r + 1) for db in range(-r, r + 1)
                if (w := (v[0] + da, v[1] + db)) in pts
                and math.hypot(pts[w][0] - x, pts[w][1] - y) <= tol}
    return sensed


def search_steps(masks: dict[Label, int], starts: list[Label],
                 sensed: Callable[[Label], set[Label]], limit: int = 1_000_000) -> int | None:
    """Steps until every vertex of `masks` (T^ with its blocked-edge masks, as
    `omniscient.edge_masks` gives them) is visited; None past `limit` steps.

    Deterministic: pairs are taken in (distance, robot index, vertex) order. A frontier
    vertex is always reachable over known vertices (each vertex of T^ is joined to a visited
    one along free edges, and a visited vertex's neighbours are sensed), so every step
    brings at least one robot nearer to a new vertex and the loop ends."""
    if any(s not in masks for s in starts):
        raise ValueError("every start must be a vertex of T^")
    steps = free_steps(masks)
    pos = list(starts)
    visited = set(pos)
    known: set[Label] = set()
    for v in pos:
        known |= sensed(v)
    k = 0
    while len(visited) < len(masks):
        if k >= limit:
            return None
        k += 1
        for i, g in enumerate(_goals(steps, pos, known, visited)):
            pos[i] = g
            visited.add(g)
            known |= sensed(g)
    return k


def _goals(steps: Steps, pos: list[Label], known: set[Label], visited: set[Label]
           ) -> list[Label]:
    """Each robot's next vertex: the greedy matching of robots to distinct frontier vertices
    in (distance, robot index, vertex) order, found by breadth-first searches that advance
    level by level together and stop at each robot's match; a robot left without one heads
    for the nearest frontier vertex it reaches (taken or not), and one that reaches none
    stays."""
    n = len(pos)
    parent: list[dict[Label, Label]] = [{p: p} for p in pos]
    level = [[p] for p in pos]
    nearest: list[Label | None] = [None] * n
    goal: list[Label | None] = [None] * n
    taken: set[Label] = set()
    open_ = list(range(n))
    while open_:
        still = []
        for i in open_:
            nxt = []
            for u in level[i]:
                for w in steps(u):
                    if w in known and w not in parent[i]:
                        parent[i][w] = u
                        nxt.append(w)
            level[i] = nxt
            fresh = sorted(w for w in nxt if w not in visited)
            if fresh and nearest[i] is None:
                nearest[i] = fresh[0]
            free = [w for w in fresh if w not in taken]
            if free:
                goal[i] = free[0]
                taken.add(free[0])
            elif nxt:
                still.append(i)
        open_ = still
    out = []
    for i, g in enumerate(goal):
        g = g if g is not None else nearest[i]
        if g is None:
            out.append(pos[i])
            continue
        while parent[i][g] != pos[i]:
            g = parent[i][g]
        out.append(g)
    return out

"""`cycle`: the team patrols one closed walk over the whole map, evenly spaced on the step clock.

Until its map is complete (no unvisited vertex known), a robot searches as `split` does. A
complete map is T^ itself, and the robots of one grid share its labels, so every robot works
out the same closed walk over it (`tour`) with no message sent. Robot i of n owns a slot that
stands on walk position (k + (i - 1) L / n) mod L at step k of the shared step clock: n slots
evenly spaced along the walk of length L, each a vertex a step ahead, so once every robot is
on its slot each vertex is passed about every L / n steps. A robot joins after its search at
a walk position near its slot (`_meeting`: the one that keeps the worst idleness of its first
lap lowest, by the last visits it knows of), waits there if early, and from then on walks
the walk in order, waiting whenever it is ahead of its slot (a robot that joined late trails
it). Last visits travel over the radio (`RadioMessage.visits`) until the robot has joined.

The walk goes along free edges only: walls thinner than a side lie between free vertices. A
robot on a vertex knows which of its six edges are free (it senses them), so each visited
vertex's blocked-edge mask travels over the radio with the map (`RadioMessage.edges`), and a
complete map with every mask is the same in every robot.

What this assumes beyond the search: the shared step clock (sim time on /clock; a real team
keeps its clocks in sync) and ids 1..n. A lost robot leaves its slot empty: the vertices
behind it wait up to twice as long.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from functools import lru_cache

from ..grid import NEIGHBOUR_OFFSETS, Label
from ..messages import VISITED
from . import paths
from .base import View
from .split import Split

TOUR_STARTS = 16      # starts tried for the closed walk ...
TOUR_WORK = 20_000    # ... within about this many vertex visits (one start at 20,000 vertices)
Masks = frozenset[tuple[Label, int]]  # (vertex, 1 + mask of its blocked edges)


def free_steps(masks: dict[Label, int]) -> Callable[[Label], list[Label]]:
    """The neighbours of a vertex along free edges: both ends must say the edge is free."""
    def steps(u: Label) -> list[Label]:
        out = []
        mu = masks[u] - 1
        for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS):
            w = (u[0] + da, u[1] + db)
            if w in masks and not mu >> i & 1 and not (masks[w] - 1) >> ((i + 3) % 6) & 1:
                out.append(w)
        return out
    return steps


def distances(steps: Callable[[Label], list[Label]], start: Label) -> dict[Label, int]:
    """Grid distance along free edges from `start` to every vertex joined to it."""
    dist = {start: 0}
    queue = deque([start])
    while queue:
        u = queue.popleft()
        for w in steps(u):
            if w not in dist:
                dist[w] = dist[u] + 1
                queue.append(w)
    return dist


def _path(steps: Callable[[Label], list[Label]], start: Label,
          goal: Callable[[Label], bool]) -> list[Label]:
    """The vertices after `start` up to the nearest one that satisfies `goal` (breadth-first,
    in NEIGHBOUR_OFFSETS order, so every robot finds the same path)."""
    parent: dict[Label, Label] = {start: start}
    queue = deque([start])
    while queue:
        u = queue.popleft()
        for w in steps(u):
            if w in parent:
                continue
            parent[w] = u
            if goal(w):
                return paths.path_to(parent, start, w)
            queue.append(w)
    raise ValueError("the vertices are not connected along free edges")


def component(steps: Callable[[Label], list[Label]], start: Label) -> set[Label]:
    """The vertices joined to `start` along free edges. T^ is joined to the robots' vertices
    at the end of stage 1, so a robot that ended stage 1 in a pocket (a room whose only
    edges to the rest are blocked) patrols the pocket: its T^ part is all it can reach."""
    return set(distances(steps, start))


@lru_cache(maxsize=8)
def tour(vertices: Masks) -> tuple[Label, ...]:
    """A closed walk through every vertex along free edges: consecutive entries, and the last
    and the first, are joined by a free edge. `vertices` pairs each vertex with 1 + the mask
    of its neighbours not reachable along a free edge (bit i: NEIGHBOUR_OFFSETS[i]).

    The shortest of `_walk_from` a few starts spread over the sorted vertices (as many as
    TOUR_WORK vertex visits allow, at most TOUR_STARTS; ties to the earlier start): the walk
    is greedy, and where it starts decides how many dead ends it must walk back out of (up
    to 8 % shorter on the project's maps). Deterministic: a function of the set alone."""
    masks = dict(vertices)
    if not masks:
        return ()
    order = sorted(masks)
    k = max(1, min(TOUR_STARTS, TOUR_WORK // len(order)))
    walks = [_walk_from(masks, order[i * len(order) // k]) for i in range(k)]
    return min(walks, key=len)


def _walk_from(masks: dict[Label, int], start: Label) -> tuple[Label, ...]:
    """From `start`, greedily to the unwalked neighbour with the fewest unwalked neighbours
    of its own (Warnsdorff's rule: no dead ends left behind to come back for), ties to the
    smallest turn; with none left, along a shortest path to the nearest unwalked vertex; at
    the end, back to the start."""
    steps = free_steps(masks)
    left = set(masks) - {start}
    walk = [start]
    u, heading = start, 0
    while left:
        options = []
        for w in steps(u):
            if w in left:
                i = NEIGHBOUR_OFFSETS.index((w[0] - u[0], w[1] - u[1]))
                onward = sum(x in left for x in steps(w))
                turn = min((i - heading) % 6, (heading - i) % 6)
                options.append((onward, turn, i, w))
        if options:
            _, _, heading, w = min(options)
            step = [w]
        else:
            step = _path(steps, u, left.__contains__)
            prev = step[-2] if len(step) > 1 else u
            heading = NEIGHBOUR_OFFSETS.index((step[-1][0] - prev[0], step[-1][1] - prev[1]))
        walk.extend(step)
        left.difference_update(step)
        u = step[-1]
    if len(walk) > 1 and start not in steps(u):
        walk.extend(_path(steps, u, start.__eq__)[:-1])
    return tuple(walk)


class Cycle(Split):
    name = "cycle"
    modes = ("patrol",)
    uses_edges = True
    edges_everywhere = True  # the walk needs every vertex's mask, not only the walls

    def reset(self) -> None:
        super().reset()
        self.walk: tuple[Label, ...] = ()
        self.walk_of = -1       # the visited count the walk was made for
        self.at: int | None = None  # the walk position the robot stands on or heads for
        self.steps: Callable[[Label], list[Label]] = lambda u: []  # free edges of the walk's map

    def choose(self, view: View) -> Label | None:
        m = view.robot_map
        if m.has_unvisited() or not m.visited_count:
            return super().choose(view)
        self.note_edges(view)
        self.plan, self.goal = [], None
        if self.walk_of != m.visited_count:
            visited = [v for v, s in m.states.items() if s == VISITED]
            if any(v not in view.edges for v in visited):
                # some visited vertex's edges have not reached us yet: patrol at random
                return self.any_neighbour(view)
            masks = {v: view.edges[v] for v in visited}
            self.steps = free_steps(masks)
            part = component(self.steps, view.here)
            self.walk = tour(frozenset((v, masks[v]) for v in part))
            self.walk_of, self.at = m.visited_count, None
        n = len(self.walk)
        slot = self.slot(view.step)
        if self.at is None:
            self.at = self._meeting(view, slot)
        if view.here == self.walk[self.at]:
            ahead = (self.at - slot) % n
            if 0 < ahead <= n // 2:
                return view.here                          # early: wait for the slot
            self.at = (self.at + 1) % n
        return self._towards(view, self.walk[self.at])

    def slot(self, step: int) -> int:
        """The walk position the robot's slot stands on at `step` of the shared clock."""
        n = len(self.walk)
        return (step + (self.me - 1) % self.team * n // self.team) % n

    @property
    def uses_visits(self) -> bool:  # type: ignore[override]
        """Last visits travel over the radio until the robot has joined the walk: `_meeting`
        reads them once, and sharing them while patrolling would add a raise per robot and
        step for nothing."""
        return getattr(self, "at", None) is None

    def _meeting(self, view: View, slot: int) -> int:
        """Where to join the walk: the position j of the robot's first lap (the L / n
        positions from its slot's) that keeps the largest idleness over that lap lowest, from
        the last visits the robot knows of (a vertex it knows no visit of counts as visited
        at step 0). The part of the lap before j is skipped: it waits for the robot behind,
        L / n steps more. From j on the robot visits it, late by however much later than its
        slot it reaches j; a late robot trails its slot for good, so lateness counts twice.
        Distances go along free edges: the robot's own map takes unseen edges for free, and
        through walls thinner than a side robots aimed for positions they reached far too
        late."""
        dist = distances(self.steps, view.here)
        n = len(self.walk)
        arc = max(1, n // self.team)
        idle = [view.step - view.visits.get(self.walk[(slot + x) % n], 0) + x
                for x in range(arc)]
        skipped = [0] * (arc + 1)                   # worst idleness of the first x, skipped
        for x in range(arc):
            skipped[x + 1] = max(skipped[x], idle[x] + arc)
        mine = [0] * (arc + 1)                      # worst idleness from x on, visited
        for x in range(arc - 1, -1, -1):
            mine[x] = max(mine[x + 1], idle[x])
        best = (float("inf"), 0, slot)             # ties to the smaller lag
        for lag in range(arc):
            j = (slot + lag) % n
            late = max(0, dist.get(self.walk[j], 2 * n) - lag)
            best = min(best, (max(skipped[lag], mine[lag] + late) + late, lag, j))
        return best[2]

    def _towards(self, view: View, goal: Label) -> Label | None:
        """A step towards `goal`: straight there when it is a neighbour (on the walk it always
        is), else along a shortest path over free edges (joining the walk)."""
        if goal in view.candidates:
            return goal
        if goal != view.here:
            try:
                hop = _path(self.steps, view.here, goal.__eq__)[0]
            except ValueError:   # not joined along free edges: cannot happen on one component
                hop = None
            if hop in view.candidates:
                return hop
        return self.any_neighbour(view)

"""`split`: the team splits the known frontier among itself instead of chasing it together.

Robots that hear each other hold nearly the same map (they merge it every step), so each can
work out the same division of labour locally: every unvisited vertex it knows goes to the
robot nearest to it along the grid — itself, a robot it perceives within rc (range and
bearing), or the target that robot declared over the radio — ties to the lower id. The robot
heads for the nearest vertex that falls to itself, and of several at that distance for the one
a lone robot's sweep (below) would take: a robot that keeps to its heading within its own
ground leaves less behind it to come back for (at 12 robots 4-10 % fewer steps than ties broken
by bordering vertices alone on six of the seven maps of the README's table). Where nothing falls
to it, it takes an unvisited neighbour as far from the others as it can, or else heads for the
frontier vertex with the fewest robots it perceives nearer to it than itself, the nearest of
those (the rank of MinPos, Bautin et al. 2012): robots left without ground of their own fan out
to different parts of the frontier instead of queueing behind the same robot. A vertex a peer
stands on or declared is treated as visited: the map learns of such a visit only a step or two
later (the radio's latency).

A robot that hears nobody sweeps on its own: the unvisited neighbour that borders most visited
or blocked vertices (so it leaves no holes to come back for), plus `HEADING` times the cosine
of its bearing off the robot's heading, else the nearest unvisited vertex. The heading is
fixed at the first stage-2 step and points away from the grid's q, the team's centre after
consensus: robots fan out from where they started, which is what keeps teams with a short
radio from sweeping one another's ground unknowingly.

The radio carries each robot's target (`RadioMessage.target`, a label of the message's grid
like map entries): one vertex per message. It also carries the walls robots have seen: a wall
thinner than a side lies between two free vertices, and a robot learns of it only by standing
next to it (the edge leaves W), so each robot shares, for the vertices where it saw one, that
vertex's blocked-edge mask (`RadioMessage.edges`, the record `cycle` keeps of every vertex),
and its searches go around the walls teammates saw instead of planning through them (on
`apartment`, whose rooms are walled off by such walls, 7 % fewer steps at 12 robots).

Completion is certain: the division changes as robots move, so after `PATIENCE` steps without
a change of its map a robot commits to the plan to its nearest unvisited vertex, which it
keeps until the map changes — and the map only changes finitely often.
"""

from __future__ import annotations

import math
from itertools import islice

from ..grid import NEIGHBOUR_OFFSETS, Label, neighbours
from ..messages import BLOCKED, VISITED
from . import paths
from .base import View
from .nearest import Nearest

PATIENCE = 50  # steps without a map change before the robot stops re-dividing and commits
HEADING = 4.0  # weight of the heading's cosine against one bordering visited/blocked vertex


def _enclosure(states: dict[Label, int], v: Label) -> int:
    """How many of v's neighbours are done with (visited or blocked)."""
    return sum(states.get(w, 0) in (VISITED, BLOCKED) for w in neighbours(v))


class Split(Nearest):
    name = "split"
    heading_weight = HEADING
    uses_edges = True         # the walls robots saw travel over the radio ...
    edges_everywhere = False  # ... from the vertices where they saw them

    def reset(self) -> None:
        super().reset()
        self.walls_at = 0  # the entries of the edges record already taken into `blocked`
        self.goal: Label | None = None
        self.idle_since = (-1, 0)  # (map log length, steps spent re-dividing at that length)
        self.heading: float | None = None  # radians, own frame

    def _steer(self, view: View) -> None:
        """Fix the heading once: away from q, else from the robots perceived, else at random.

        After stage 1, q is a weighted average of the robots' start positions in each
        robot's own frame (eq. 1 averages them), so "away from q" fans the team out from its
        centre with nothing sent over the radio; a robot standing on q looks at its peers.
        """
        if self.heading is not None:
            return
        here, q = view.grid.vertex(view.here), view.grid.q
        if math.hypot(here[0] - q[0], here[1] - q[1]) > 0.5 * view.grid.side:
            self.heading = math.atan2(here[1] - q[1], here[0] - q[0])
        elif view.others:
            cx = sum(p[0] for p in view.others.values()) / len(view.others)
            cy = sum(p[1] for p in view.others.values()) / len(view.others)
            if math.hypot(here[0] - cx, here[1] - cy) > 1e-9 * view.grid.side:
                self.heading = math.atan2(here[1] - cy, here[0] - cx)
        if self.heading is None:
            self.heading = float(self.rng.uniform(0.0, 2.0 * math.pi))

    @property
    def target(self) -> Label | None:
        return self.goal

    def note_edges(self, view: View) -> None:
        """The edges the robot saw leave W, and those its map's records say others saw:
        each entry of the edges record is a vertex with 1 + the mask of its neighbours it
        has no free edge to; a neighbour that is itself blocked needs no edge in the cut.
        Entries only ever join the record (a vertex's mask is what its sensing gives), so
        those after the ones taken in already are the new ones."""
        super().note_edges(view)
        edges = view.edges
        if len(edges) == self.walls_at:
            return
        states = view.robot_map.states
        for v, mask in islice(edges.items(), self.walls_at, None):
            bits = mask - 1
            for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS):
                if bits >> i & 1:
                    w = (v[0] + da, v[1] + db)
                    if states.get(w, 0) != BLOCKED:
                        self.blocked.add(v, w)
        self.walls_at = len(edges)

    def choose(self, view: View) -> Label | None:
        self.note_edges(view)
        m = view.robot_map
        if not m.has_unvisited():
            self.plan, self.goal = [], None
            return None                                   # eq. (5)
        self._steer(view)
        n_log, spent = self.idle_since
        spent = spent + 1 if n_log == len(m.log) else 0
        self.idle_since = (len(m.log), spent)
        unvisited = [c for c in sorted(view.candidates) if not m.visited(c)]
        # A vertex a peer stands on or is about to step on is as good as visited: our map
        # only learns of its visit a step or two later (the radio's latency).
        taken = {view.grid.label(p) for p in view.others.values()} | set(view.claims.values())
        free = [c for c in unvisited if c not in taken]
        if free or not unvisited:
            unvisited = free
        if not view.others or spent > PATIENCE:
            nxt = self._alone(view, unvisited)
        else:
            nxt = self._divide(view, unvisited)
        self.goal = self.plan[-1] if self.plan else nxt
        return nxt

    def _alone(self, view: View, unvisited: list[Label]) -> Label | None:
        if not unvisited:
            return self.follow(view)
        self.plan = []
        score = self._sweep_score(view, unvisited)
        best = max(score)
        return self.draw([c for c, s in zip(unvisited, score, strict=True) if s >= best - 1e-9])

    def _sweep_score(self, view: View, vertices: list[Label]) -> list[float]:
        """How well each vertex keeps a sweep going: the visited or blocked vertices it
        borders (no holes left behind), plus `heading_weight` times the cosine of its
        bearing off the heading (onward, away from the team's centre)."""
        states = view.robot_map.states
        assert self.heading is not None
        here = view.grid.vertex(view.here)
        score = []
        for c in vertices:
            p = view.grid.vertex(c)
            along = math.cos(math.atan2(p[1] - here[1], p[0] - here[0]) - self.heading)
            score.append(_enclosure(states, c) + self.heading_weight * along)
        return score

    def _divide(self, view: View, unvisited: list[Label]) -> Label | None:
        m = view.robot_map
        order = tuple(NEIGHBOUR_OFFSETS[i] for i in self.rng.permutation(6))
        stand = [(j, view.grid.label(p)) for j, p in view.others.items()]
        peers = stand + [(j, t) for j, t in view.claims.items() if j in view.others]
        found: list[Label] = []
        for unknown in (False, True):
            dist, parent, mine = paths.territory(m, self.me, view.here, peers, self.blocked,
                                                 order, unknown)
            if mine:
                break
            # nothing falls to us: our own distances to every unvisited vertex we reach
            dist, parent, found = paths.search(m, view.here, self.blocked, order, unknown,
                                               stop_at_first=False)
            if found:
                break
        if mine:
            # territory gives only the nearest of our own: the one a sweep takes next
            score = dict(zip(mine, self._sweep_score(view, mine), strict=True))
            best = max(mine, key=score.__getitem__)       # the first of equal scores
        elif not found:
            return self.follow(view)
        elif unvisited:
            self.plan = []
            return self._farthest_from_others(view, unvisited)
        else:
            # ranked by where the robots stand: a declared target moves as its robot
            # re-divides, and counting it as well made no team faster
            rank = paths.ranks(m, dist, self.me, stand, found, self.blocked, unknown)
            best = min(found, key=lambda v: (rank[v], dist[v]))
        self.plan = paths.path_to(parent, view.here, best)
        self.planned_at = -1  # re-divide at the next step
        nxt = self.plan[0]
        return nxt if nxt in view.candidates else self.follow(view)

    def _farthest_from_others(self, view: View, unvisited: list[Label]) -> Label:
        pts = [view.grid.vertex(c) for c in unvisited]
        clearance = [min(math.hypot(p[0] - o[0], p[1] - o[1]) for o in view.others.values())
                     for p in pts]
        best = max(clearance)
        return self.draw([c for c, d in zip(unvisited, clearance, strict=True)
                          if d >= best - 1e-9 * view.grid.side])

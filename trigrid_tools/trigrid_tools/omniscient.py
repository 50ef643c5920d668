"""What a team that knew T^ in advance could do: a yardstick for the search policies.

The lower bound max(ceil((|T^| - n) / n), e) is not reachable on most maps even by a team
that knows the map: the robots start together, and rooms are dead ends that must be walked
out of again. `cover_steps` plans with everything the robots lack — T^, its free edges,
every robot's vertex, no radio limit — the way a planner would: one closed walk through T^
(`cycle.tour`, the patrol's walk) cut into n pieces, each robot walking to one end of its
piece and then along it. The last robot's finishing step bounds the best possible search
time from above, so that a policy's lb_ratio can be read against what any team would pay.
Not a policy: robots never know T^ in advance.
"""

from __future__ import annotations

from collections.abc import Callable

from trigrid_agent.grid import NEIGHBOUR_OFFSETS, Grid, Label
from trigrid_agent.policy.cycle import distances, free_steps, tour
from trigrid_world.mapfile import WorldMap
from trigrid_world.world import segment_in_w

ROTATIONS = 100  # walk positions tried as the first piece's start, spread over the walk


def edge_masks(wmap: WorldMap, ref: Grid, vertices: set[Label]) -> dict[Label, int]:
    """Each vertex of T^ with 1 + the mask of its neighbours it has no free edge to (bit i:
    NEIGHBOUR_OFFSETS[i]), the form `cycle.tour` takes."""
    free = wmap.free
    masks = {}
    for u in vertices:
        pu, mask = ref.vertex(u), 0
        for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS):
            w = (u[0] + da, u[1] + db)
            if w not in vertices or not segment_in_w(free, pu, ref.vertex(w)):
                mask |= 1 << i
        masks[u] = 1 + mask
    return masks


def cover_steps(masks: dict[Label, int], starts: list[Label]) -> int:
    """Steps until every vertex is visited when the robots on `starts` follow the plan; each
    part of T^ joined along free edges is planned with the robots that stand in it."""
    steps = free_steps(masks)
    left, worst = set(masks), 0
    while left:
        part = set(distances(steps, min(left)))
        left -= part
        mine = [s for s in starts if s in part]
        if mine and len(part) > 1:
            worst = max(worst, _split_walk({u: masks[u] for u in part}, steps, mine))
    return worst


def _split_walk(masks: dict[Label, int], steps: Callable[[Label], list[Label]],
                starts: list[Label]) -> int:
    """The fewest steps M for which the walk, begun at one of up to ROTATIONS positions, is
    cut into pieces each walked by one robot within M. Piece after piece, the free robot
    that can cover the most of the walk from where the last piece ended takes it: entering
    at its near end (d steps away, then M - d more positions) or walking to its far end and
    back along it. Greedy, so an upper bound on the best cut. The pieces end where every
    vertex has been passed: the walk's way back to its start is not needed."""
    walk = tour(frozenset(masks.items()))
    near = [distances(steps, s) for s in starts]   # free steps never leave a part
    length = len(walk)
    need = _spans(walk)

    def longest(dist: dict[Label, int], at: int, room: int, m: int) -> int:
        """The most walk positions from `at` (at most `room`) one robot covers within m."""
        forward = m - dist[walk[at % length]] + 1
        # backward: the largest k with dist(W[at + k - 1]) + k - 1 <= m; consecutive walk
        # vertices are neighbours, so that sum never falls as k grows: bisect
        lo, hi = 0, min(m + 1, room)
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if dist[walk[(at + mid - 1) % length]] + mid - 1 <= m:
                lo = mid
            else:
                hi = mid - 1
        return max(forward, lo)

    def fits(rotation: int, m: int) -> bool:
        p, free = 0, list(range(len(starts)))
        while p < need[rotation]:
            if not free:
                return False
            k, r = max((longest(near[r], rotation + p, need[rotation] - p, m), -r)
                       for r in free)
            if k <= 0:
                return False
            free.remove(-r)
            p += k
        return True

    best = length + max(max(d.values()) for d in near)  # one robot walks it all: always fits
    for rotation in range(0, length, max(1, length // ROTATIONS)):
        if not fits(rotation, best - 1):
            continue
        lo, hi = 0, best - 1       # fits(hi); find the least m that fits
        while lo < hi:
            mid = (lo + hi) // 2
            if fits(rotation, mid):
                hi = mid
            else:
                lo = mid + 1
        best = lo
    return best


def _spans(walk: tuple[Label, ...]) -> list[int]:
    """For each start position of the closed walk, how many positions from there (going
    round) pass every vertex: a sliding window over the walk twice over."""
    length, distinct = len(walk), len(set(walk))
    count: dict[Label, int] = {}
    out, end = [], 0
    for start in range(length):
        while len(count) < distinct:
            v = walk[end % length]
            count[v] = count.get(v, 0) + 1
            end += 1
        out.append(end - start)
        v = walk[start]
        count[v] -= 1
        if not count[v]:
            del count[v]
    return out

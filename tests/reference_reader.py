"""A reader of trigrid's bags built from the README's definitions alone, with no trigrid import.

Issues 7 and 10 are checked by people who recompute the figures from the bag with their own
reader. `trigrid inspect` recomputes them too, but with the project's own grid, T^ and
scoring code, so it cannot tell whether the README says enough for an outsider. This module
is such an outsider: `rosbags` to decode, shapely for W, plain trigonometry for the
lattice, and the rules as README.md states them (one grid, visits, T^, the lower bound,
idleness, finds). A run whose team takes another lattice after T^ was built (see Robustness)
is beyond it: it takes the first agreement only.
"""

from __future__ import annotations

import json
import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import shapely
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

FIGURES = ("consensus_steps", "vertices", "visited_at_agreement", "farthest_vertex",
           "lower_bound", "search_steps", "lb_ratio")  # summary.json keys recomputed
ONE_GRID = 1e-4   # radians and sides: grids this close are one (README, "What a reader ...")
VISIT = 1e-2      # sides: a robot this close to a vertex of T^ stands on it
STEPS = ((1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1))  # a vertex's six neighbours
SEARCH = 2        # the stage number of stage 2 in /trigrid/world_state


@dataclass
class Recording:
    info: Any                                    # trigrid_msgs/RunInfo
    states: list[Any] = field(default_factory=list)  # trigrid_msgs/WorldState, by step
    summary: dict = field(default_factory=dict)  # the run's own account, to compare with


def read(bag: Path) -> Recording:
    store = get_typestore(Stores.ROS2_JAZZY)
    info, states, summary = None, [], {}
    topics = ("/trigrid/run_info", "/trigrid/world_state", "/trigrid/summary")
    with Reader(bag) as r:
        for c in r.connections:  # the bag carries its own schemas
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        wanted = [c for c in r.connections if c.topic in topics]
        for c, _, raw in r.messages(connections=wanted):
            msg = store.deserialize_cdr(raw, c.msgtype)
            if c.topic == topics[0]:
                info = msg
            elif c.topic == topics[1]:
                states.append(msg)
            else:
                summary = json.loads(msg.summary_json)
    if info is None:
        raise ValueError(f"{bag}: no /trigrid/run_info")
    return Recording(info, states, summary)


class Lattice:
    """Vertices q + a u + b v of the grid (theta, q) with side s, u and v 60 degrees apart."""

    def __init__(self, theta: float, q: tuple[float, float], side: float) -> None:
        self.q, self.side = q, side
        self.u = (side * math.cos(theta), side * math.sin(theta))
        self.v = (side * math.cos(theta + math.pi / 3), side * math.sin(theta + math.pi / 3))
        self.det = self.u[0] * self.v[1] - self.u[1] * self.v[0]

    def point(self, lb: tuple[int, int]) -> tuple[float, float]:
        return (self.q[0] + lb[0] * self.u[0] + lb[1] * self.v[0],
                self.q[1] + lb[0] * self.u[1] + lb[1] * self.v[1])

    def coords(self, p: tuple[float, float]) -> tuple[float, float]:
        dx, dy = p[0] - self.q[0], p[1] - self.q[1]
        return ((dx * self.v[1] - dy * self.v[0]) / self.det,
                (self.u[0] * dy - self.u[1] * dx) / self.det)

    def standing_on(self, p: tuple[float, float]) -> tuple[int, int] | None:
        a, b = self.coords(p)
        lb = (round(a), round(b))
        x = self.point(lb)
        return lb if math.hypot(x[0] - p[0], x[1] - p[1]) <= VISIT * self.side else None

    def same(self, theta: float, q: tuple[float, float]) -> bool:
        d = (theta - math.atan2(self.u[1], self.u[0])) % (math.pi / 3)
        if min(d, math.pi / 3 - d) > ONE_GRID:
            return False
        a, b = self.coords(q)
        x = self.point((round(a), round(b)))
        return math.hypot(x[0] - q[0], x[1] - q[1]) <= ONE_GRID * self.side


def _xy(p: Any) -> tuple[float, float]:
    return (float(p.x), float(p.y))


def _live(st: Any) -> list[int]:
    return [j for j in range(len(st.robot_ids)) if not st.lost[j]]


def recompute(rec: Recording) -> dict[str, Any]:
    """Every figure the README says the bag holds, by its rules."""
    info = rec.info
    side = float(info.side)
    agreed = None
    for st in rec.states:
        live = _live(st)
        if live and all(st.stages[j] == SEARCH for j in live):
            grid = Lattice(float(st.grid_theta[live[0]]), _xy(st.grid_q[live[0]]), side)
            if all(grid.same(float(st.grid_theta[j]), _xy(st.grid_q[j])) for j in live[1:]):
                agreed = (st, grid)
                break
    if agreed is None:
        return {"consensus_steps": None}
    st0, grid = agreed
    live0 = _live(st0)
    w = shapely.Polygon([_xy(p) for p in info.boundary.points],
                        [[_xy(p) for p in o.points] for o in info.obstacles])
    inside: dict[Any, bool] = {}

    def free(a: tuple[int, int], b: tuple[int, int]) -> bool:
        key = (min(a, b), max(a, b))
        if key not in inside:
            inside[key] = bool(w.covers(shapely.LineString([grid.point(a), grid.point(b)])))
        return inside[key]

    dist: dict[tuple[int, int], int] = {}
    queue: deque[tuple[int, int]] = deque()
    for j in live0:
        lb = grid.standing_on(_xy(st0.positions[j]))
        if lb is not None and lb not in dist and w.covers(shapely.Point(grid.point(lb))):
            dist[lb] = 0
            queue.append(lb)
    while queue:
        x = queue.popleft()
        for da, db in STEPS:
            y = (x[0] + da, x[1] + db)
            if y not in dist and free(x, y):
                dist[y] = dist[x] + 1
                queue.append(y)
    out: dict[str, Any] = {"consensus_steps": int(st0.step), "vertices": len(dist)}
    first: dict[tuple[int, int], int] = {}
    last: dict[tuple[int, int], int] = {}
    covered = None
    idle_sum, idle_n, worst = 0, 0, 0
    patrol = rec.summary.get("mode") == "patrol"
    for st in rec.states:
        for j in _live(st):
            if st.stages[j] == SEARCH:
                lb = grid.standing_on(_xy(st.positions[j]))
                if lb in dist:
                    first.setdefault(lb, int(st.step))
                    last[lb] = int(st.step)
        if covered is None and st.step >= st0.step and len(first) == len(dist):
            covered = int(st.step)
        elif patrol and covered is not None:
            ages = [int(st.step) - last[x] for x in dist]
            idle_sum, idle_n = idle_sum + sum(ages), idle_n + len(ages)
            worst = max(worst, max(ages))
    left = [d for x, d in dist.items() if first.get(x, st0.step + 1) > st0.step]
    n = len(live0)
    out["visited_at_agreement"] = len(dist) - len(left)
    out["farthest_vertex"] = max(left, default=0)
    out["lower_bound"] = max(-(-len(left) // n), out["farthest_vertex"]) if left else 0
    out["search_steps"] = None if covered is None else covered - int(st0.step)
    out["lb_ratio"] = (round(out["search_steps"] / out["lower_bound"], 4)
                       if covered is not None and out["lower_bound"] else None)
    if patrol and idle_n:
        out["idleness_average"] = idle_sum / idle_n  # the summary rounds to 6 decimals
        out["idleness_worst"] = worst
    if rec.summary.get("targets"):
        out["finds"] = [_found(rec, float(t["x"]), float(t["y"])) for t in rec.summary["targets"]]
    return out


def _found(rec: Recording, x: float, y: float) -> tuple[int, int] | None:
    """(step, robot) of the first live stage-2 robot within rs of (x, y) once the targets are
    in the world state (random ones are hidden when the team agrees), lowest id first."""
    reach = float(rec.info.sensing_range) + 1e-3 * float(rec.info.side)  # rs, and rounding
    for st in rec.states:
        if not len(st.targets):
            continue
        near = [int(st.robot_ids[j]) for j in _live(st) if st.stages[j] == SEARCH
                and math.hypot(st.positions[j].x - x, st.positions[j].y - y) <= reach]
        if near:
            return (int(st.step), min(near))
    return None


def mismatches(got: dict[str, Any], summary: dict) -> list[tuple[str, Any, Any]]:
    """(figure, recomputed, the summary's) for every figure `recompute` gave that differs."""
    out = [(k, got[k], summary.get(k)) for k in FIGURES if got.get(k) != summary.get(k)]
    if summary.get("mode") == "patrol":
        mine, theirs = got.get("idleness_average"), summary.get("idleness_average")
        if (mine is None) != (theirs is None) or (
                mine is not None and not math.isclose(mine, theirs, abs_tol=1e-6)):
            out.append(("idleness_average", mine, theirs))
        if got.get("idleness_worst") != summary.get("idleness_worst"):
            out.append(("idleness_worst", got.get("idleness_worst"),
                        summary.get("idleness_worst")))
    if summary.get("targets"):
        theirs = [None if t["found_step"] is None else (t["found_step"], t["found_by"])
                  for t in summary["targets"]]
        if got["finds"] != theirs:
            out.append(("finds", got["finds"], theirs))
    return out

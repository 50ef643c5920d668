"""Map files: loading and validation, and W = R minus the obstacles (Definition 2.1).

Every problem with a map is a MapError whose message names the problem and the fix, so the
CLI can print one line and exit 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import shapely
import yaml
from shapely.geometry import Point, Polygon
from shapely.validation import explain_validity

from trigrid_agent.grid import Point as XY

from . import occupancy

DEFAULT_MAP = "paper_like"
SQRT3 = math.sqrt(3.0)
MAX_VERTICES = 200_000   # grid vertices a map may hold
MIN_VERTICES = 10        # and at least: fewer is no search
MAX_COORDINATE = 1e6     # metres
MAX_SENSING_SIDES = 20   # sensing cost grows with (rs / side) ** 2


class MapError(ValueError):
    """A map or its parameters cannot be used; the message says why and what to do."""


@dataclass(frozen=True)
class WorldMap:
    name: str
    boundary: Polygon
    obstacles: tuple[Polygon, ...]
    free: Polygon          # W: the region minus the obstacles
    side: float
    sensing_range: float
    comm_range: float
    start: tuple[XY, ...] | None
    text: str              # the YAML as loaded
    targets: tuple[XY, ...] = ()  # hidden targets of a target search, in W

    def with_params(
        self,
        side: float | None = None,
        sensing_range: float | None = None,
        comm_range: float | None = None,
    ) -> WorldMap:
        out = WorldMap(
            self.name, self.boundary, self.obstacles, self.free,
            self.side if side is None else side,
            self.sensing_range if sensing_range is None else sensing_range,
            self.comm_range if comm_range is None else comm_range,
            self.start, self.text, self.targets,
        )
        check_ranges(out.side, out.sensing_range, out.comm_range)
        if out.side != self.side:
            check_grid_fits(out.free, out.side)
        return out


def embedded_maps() -> list[str]:
    root = resources.files("trigrid_world.maps")
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def resolve(spec: str | None) -> tuple[str, str]:
    """(text, origin) of a map given as a file path or an embedded map's name."""
    spec = spec or DEFAULT_MAP
    path = Path(spec)
    if path.is_file():
        try:
            return path.read_text(encoding="utf-8"), str(path)
        except (OSError, UnicodeDecodeError) as exc:
            raise MapError(f"cannot read map file {spec}: {exc}") from None
    if spec in embedded_maps():
        text = resources.files("trigrid_world.maps").joinpath(f"{spec}.yaml").read_text("utf-8")
        return text, f"embedded:{spec}"
    if path.exists():
        raise MapError(f"map {spec} is not a regular file")
    raise MapError(
        f"map {spec!r} not found: give a YAML file path or one of {', '.join(embedded_maps())}"
    )


def load(spec: str | None = None) -> WorldMap:
    text, origin = resolve(spec)
    return parse(text, origin)


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MapError(f"{what} must be a number, got {value!r:.60}")
    x = float(value)
    if not math.isfinite(x):
        raise MapError(f"{what} must be finite, got {value!r}")
    return x


def _points(value: Any, what: str, minimum: int) -> list[XY]:
    if not isinstance(value, list):
        raise MapError(f"{what} must be a list of [x, y] points")
    pts: list[XY] = []
    for i, p in enumerate(value):
        if not isinstance(p, list) or len(p) != 2:
            raise MapError(f"{what} point {i} must be [x, y], got {p!r:.60}")
        xy = (_number(p[0], f"{what} point {i} x"), _number(p[1], f"{what} point {i} y"))
        if max(abs(xy[0]), abs(xy[1])) > MAX_COORDINATE:
            raise MapError(f"{what} point {i} is {max(map(abs, xy)):.3g} m from the origin "
                           f"(at most {MAX_COORDINATE:.0e}): give coordinates in metres")
        pts.append(xy)
    if len(pts) < minimum:
        raise MapError(f"{what} needs at least {minimum} points, got {len(pts)}")
    return pts


def _polygon(value: Any, what: str) -> Polygon:
    pts = _points(value, what, 3)
    poly = Polygon(pts)
    if not poly.is_valid:
        raise MapError(f"{what} is not a valid polygon ({explain_validity(poly)}): "
                       "list its corners in order without self-crossings")
    if poly.area <= 0:
        raise MapError(f"{what} has zero area: its corners must not be collinear")
    return poly


def check_ranges(side: float, rs: float, rc: float) -> None:
    for name, v in (("grid side", side), ("sensing_range", rs), ("comm_range", rc)):
        if not math.isfinite(v) or v <= 0:
            raise MapError(f"{name} must be a positive number, got {v}")
    if rs > MAX_SENSING_SIDES * side:
        raise MapError(f"sensing_range {rs:g} is {rs / side:.3g} grid sides (at most "
                       f"{MAX_SENSING_SIDES}): lower it or use a larger grid side")
    if rc < SQRT3 * rs * (1 - 1e-12):
        raise MapError(
            f"comm_range {rc} is below sqrt(3)*sensing_range = {SQRT3 * rs:.4f}: "
            "the paper requires rc >= sqrt(3)*rs; raise comm_range or lower sensing_range"
        )


def check_grid_fits(free: Polygon, side: float) -> None:
    """W must hold a vertex of whatever grid the robots agree on, and not absurdly many."""
    cell = SQRT3 / 2.0 * side * side
    cells = free.area / cell if cell > 0 else math.inf
    if cells > MAX_VERTICES:
        raise MapError(f"the map holds about {cells:,.0f} grid vertices (at most "
                       f"{MAX_VERTICES:,}): use a larger grid side or a smaller region")

    # The triangular grid's covering radius is side/sqrt(3): a disk that large holds a vertex
    # of every grid of that side, a smaller free space may hold none.
    need = side / SQRT3
    have = shapely.maximum_inscribed_circle(free, tolerance=need / 100).length
    if have < need * (1 - 1e-6):
        raise MapError(f"the free space is too narrow for a grid of side {side:g}: it must hold "
                       f"a disk of radius side/sqrt(3) = {need:.3g} m (its widest is "
                       f"{have:.3g} m); use a smaller grid side")


def _points_in_w(value: Any, key: str, free: Polygon) -> tuple[XY, ...]:
    """A map's list of points (starts, targets), each of which must lie in W."""
    pts = tuple(_points(value, key, 1))
    for i, p in enumerate(pts):
        if not free.covers(Point(p)):
            raise MapError(f"{key.rstrip('s')} {i + 1} {list(p)} is not in the free space: "
                           "move it inside the boundary and outside every obstacle")
    return pts


def vertex_estimate(wmap: WorldMap) -> float:
    """About how many grid vertices W holds: its area over a vertex's share of the plane."""
    return wmap.free.area / (SQRT3 / 2.0 * wmap.side * wmap.side)


def check_enough_vertices(wmap: WorldMap, targets: int = 0) -> None:
    """A run needs at least MIN_VERTICES vertices of its grid, and a target search no more
    targets than vertices; checked once the grid side is final (options may override it)."""
    cells = vertex_estimate(wmap)
    if cells < MIN_VERTICES:
        raise MapError(f"the map holds about {cells:.0f} grid vertices of side {wmap.side:g} "
                       f"(at least {MIN_VERTICES}): use a smaller grid side")
    if targets > cells:
        raise MapError(f"{targets} targets do not fit on about {cells:.0f} free grid vertices: "
                       "use fewer targets")


def parse(text: str, origin: str = "<map>") -> WorldMap:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise MapError(f"map {origin} is not valid YAML{where}") from None
    if data is None:
        raise MapError(f"map {origin} is empty: it needs boundary, obstacles, grid and robots")
    if not isinstance(data, dict):
        raise MapError(f"map {origin} must be a YAML mapping of boundary, obstacles, grid, robots")
    if occupancy.is_nav2(data):
        try:
            converted = occupancy.nav2_to_map_yaml(data, origin)
        except occupancy.OccupancyError as exc:
            raise MapError(str(exc)) from None
        return parse(converted, origin)
    unknown = set(data) - {"name", "boundary", "obstacles", "grid", "robots", "start",
                           "targets"}
    if unknown:
        raise MapError(f"map {origin} has unknown keys {sorted(unknown)}")
    if "boundary" not in data:
        raise MapError(f"map {origin} has no boundary: add boundary: [[x, y], ...]")
    name = data.get("name", Path(origin).stem)
    if not isinstance(name, str) or not name:
        raise MapError(f"map {origin}: name must be a non-empty string")
    boundary = _polygon(data["boundary"], "boundary")
    raw_obstacles = data.get("obstacles") or []
    if not isinstance(raw_obstacles, list):
        raise MapError("obstacles must be a list of polygons")
    obstacles = tuple(_polygon(o, f"obstacle {i + 1}") for i, o in enumerate(raw_obstacles))
    for i, o in enumerate(obstacles):
        if not boundary.intersects(o):
            raise MapError(f"obstacle {i + 1} lies outside the boundary: move it into the region")
    grid = data.get("grid", {})
    robots = data.get("robots", {})
    if not isinstance(grid, dict) or not isinstance(robots, dict):
        raise MapError("grid and robots must be mappings, e.g. grid: {side: 1.0}")
    side = _number(grid.get("side", 1.0), "grid.side")
    rs = _number(robots.get("sensing_range", side), "robots.sensing_range")
    rc = _number(robots.get("comm_range", 2.0 * side), "robots.comm_range")
    check_ranges(side, rs, rc)
    free = boundary
    if obstacles:
        free = boundary.difference(shapely.union_all(list(obstacles)))
    if free.is_empty or free.area <= 0:
        raise MapError("the obstacles cover the whole region: nothing is left to search")
    if free.geom_type != "Polygon":
        raise MapError(
            f"the free space is split into {len(getattr(free, 'geoms', []))} parts by the "
            "obstacles: robots cannot search all of it; join the parts or remove an obstacle"
        )
    check_grid_fits(free, side)
    start = None
    if data.get("start") is not None:
        start = _points_in_w(data["start"], "start", free)
        for i in range(len(start)):
            for j in range(i):
                if math.dist(start[i], start[j]) < 1e-6 * side:
                    raise MapError(f"starts {j + 1} and {i + 1} are the same point: robots "
                                   "on one point cannot measure a bearing to each other")
    targets: tuple[XY, ...] = ()
    if data.get("targets") is not None:
        targets = _points_in_w(data["targets"], "targets", free)
    shapely.prepare(free)
    return WorldMap(name, boundary, obstacles, free, side, rs, rc, start, text, targets)

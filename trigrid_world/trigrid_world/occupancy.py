"""Occupancy grids in, W out: nav2 map_server maps (a YAML beside a PGM/PNG) and
nav_msgs/OccupancyGrid data, turned into the polygon map format trigrid runs on.

Every field means what it means to nav2's map_server (map_io.cpp, Jazzy): a pixel's shade is
the mean of its R, G, B channels (and, in trinary mode, of its opacity too) on [0, 1];
occ = shade if negate else 1 - shade; trinary: occ > occupied_thresh is occupied, occ <
free_thresh free, the rest unknown; scale: a pixel that is not opaque is unknown, otherwise
the same thresholds with the values in between scaled to 1..99; raw: round(255 * shade) in
0..100 is that occupancy, anything else unknown. The image's top row is the map's highest
row; `origin` is the pose (x, y, yaw) of the lower-left corner of the lower-left cell.

W is the union of the free cells (occupancy 0) — occupied, unknown and partly occupied cells
are obstacles — and of that union the largest part (cells that touch only at a corner are not
connected: nothing can pass there). So a grid edge lies in W exactly when every cell it crosses
is free, and the world's motion check, which asks W, agrees with the map. The result is
written as trigrid's own map YAML (boundary = W's outline, obstacles = its holes), so a bag
carries W itself and reads back without the image.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import yaml
from shapely import affinity
from shapely.geometry import Polygon

FREE, OCCUPIED, UNKNOWN = 0, 100, -1
MODES = ("trinary", "scale", "raw")
NAV2_KEYS = {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh",
             "mode"}
# What a map_server map lacks and trigrid needs, for a typical indoor map (metres): a grid
# side about a robot's footprint, sensing within one side, a radio across a room.
DEFAULT_SIDE = 0.5
DEFAULT_SENSING = 0.5
DEFAULT_COMM = 2.0


class OccupancyError(ValueError):
    """The occupancy map cannot be used; the message says why (a MapError to the CLI)."""


def is_nav2(data: Any) -> bool:
    return isinstance(data, dict) and "image" in data and "resolution" in data


def _number(data: dict, key: str) -> float:
    v = data.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise OccupancyError(f"map_server map: {key} must be a finite number, got {v!r:.40}")
    return float(v)


def read_nav2(data: dict, origin: str) -> tuple[np.ndarray, float, tuple[float, float, float]]:
    """(occupancy values, row 0 = the map's lowest row; resolution; origin pose)."""
    unknown = set(data) - NAV2_KEYS
    if unknown:
        raise OccupancyError(f"map_server map {origin} has unknown keys {sorted(unknown)}")
    for key in ("resolution", "origin", "negate", "occupied_thresh", "free_thresh"):
        if key not in data:
            raise OccupancyError(f"map_server map {origin} has no {key} (map_server needs it)")
    res = _number(data, "resolution")
    if res <= 0:
        raise OccupancyError(f"map_server map: resolution must be positive, got {res}")
    occ_t, free_t = _number(data, "occupied_thresh"), _number(data, "free_thresh")
    for name, v in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
        if not 0.0 <= v <= 1.0:
            raise OccupancyError(f"map_server map: {name} must be in [0, 1], got {v}")
    if free_t >= occ_t:
        raise OccupancyError(f"map_server map: free_thresh {free_t} must be below "
                             f"occupied_thresh {occ_t}")
    negate = data["negate"]
    if negate not in (0, 1, True, False):
        raise OccupancyError(f"map_server map: negate must be 0 or 1, got {negate!r:.40}")
    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise OccupancyError(f"map_server map: mode must be one of {', '.join(MODES)}, "
                             f"got {mode!r:.40}")
    pose = data["origin"]
    if (not isinstance(pose, list) or len(pose) != 3
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) for v in pose)):
        raise OccupancyError(f"map_server map: origin must be [x, y, yaw], got {pose!r:.60}")
    pixels = _read_image(data["image"], origin)
    values = occupancy_from_pixels(pixels, mode, bool(negate), occ_t, free_t)
    return values[::-1], res, (float(pose[0]), float(pose[1]), float(pose[2]))


def _read_image(image: Any, origin: str) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    if not isinstance(image, str) or not image:
        raise OccupancyError(f"map_server map: image must be a file name, got {image!r:.40}")
    if origin.startswith("embedded:"):
        path = Path(str(resources.files("trigrid_world.maps").joinpath(image)))
    else:
        path = Path(image) if Path(image).is_absolute() else Path(origin).parent / image
    if not path.is_file():
        raise OccupancyError(f"map_server map: image {path} not found")
    try:
        with Image.open(path) as img:
            img.load()
            if img.mode not in ("1", "L", "LA", "P", "RGB", "RGBA", "I;16", "I"):
                raise OccupancyError(f"map_server map: image {path} is a {img.mode} raster, "
                                     "not grayscale or RGB")
            if img.mode == "P":
                img = img.convert("RGBA")
            if img.mode in ("I;16", "I"):
                arr = np.asarray(img, dtype=np.float64)
                top = 65535.0 if img.mode == "I;16" or arr.max() > 255 else 255.0
                return (arr / top * 255.0)[:, :, None]
            if img.mode == "1":
                img = img.convert("L")
            return np.asarray(img, dtype=np.float64)
    except (UnidentifiedImageError, OSError) as exc:
        raise OccupancyError(f"map_server map: cannot read image {path}: {exc}") from None


def occupancy_from_pixels(pixels: np.ndarray, mode: str, negate: bool, occupied_thresh: float,
                          free_thresh: float) -> np.ndarray:
    """map_server's per-pixel rule: occupancy -1 (unknown) or 0..100, as int8 (image rows)."""
    p = pixels if pixels.ndim == 3 else pixels[:, :, None]
    channels = p.shape[2]
    colour = p[:, :, :3] if channels >= 3 else p[:, :, :1]
    alpha = p[:, :, 3] if channels == 4 else (p[:, :, 1] if channels == 2 else None)
    if mode == "trinary" and alpha is not None:
        total = colour.sum(axis=2) + alpha      # opacity joins the mean, as map_server does
        shade = total / (colour.shape[2] + 1) / 255.0
    else:
        shade = colour.mean(axis=2) / 255.0
    occ = shade if negate else 1.0 - shade
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        pct = np.round(shade * 255.0)
        ok = (pct >= FREE) & (pct <= OCCUPIED)
        out[ok] = pct[ok].astype(np.int8)
        return out
    occupied, free = occ > occupied_thresh, occ < free_thresh
    out[occupied] = OCCUPIED
    out[free & ~occupied] = FREE
    if mode == "scale":
        between = ~occupied & ~free
        out[between] = np.rint((occ[between] - free_thresh)
                               / (occupied_thresh - free_thresh) * 100.0).astype(np.int8)
        if alpha is not None:
            out[alpha < 255] = UNKNOWN
    return out


def free_region(values: np.ndarray, resolution: float,
                pose: tuple[float, float, float]) -> Polygon:
    """W from occupancy values (row 0 = lowest): the largest 4-connected union of free cells,
    as a polygon in the map frame."""
    free = values == FREE
    if not free.any():
        raise OccupancyError("the occupancy map has no free cell: nothing to search")
    # runs of free cells per row, merged with identical runs of the rows above into rectangles
    boxes: list[tuple[int, int, int, int]] = []     # (col0, col1, row0, row1), half-open
    open_runs: dict[tuple[int, int], int] = {}      # (col0, col1) -> first row
    for r in range(free.shape[0] + 1):
        runs: set[tuple[int, int]] = set()
        if r < free.shape[0]:
            edges = np.flatnonzero(np.diff(np.concatenate(([0], free[r].view(np.int8), [0]))))
            runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))
        for run in [k for k in open_runs if k not in runs]:
            boxes.append((run[0], run[1], open_runs.pop(run), r))
        for run in runs:
            open_runs.setdefault(run, r)
    polys = shapely.box(*np.array([(c0, r0, c1, r1) for c0, c1, r0, r1 in boxes],
                                  dtype=np.float64).T)
    union = shapely.union_all(polys)
    parts = list(getattr(union, "geoms", [union]))
    best = max(parts, key=lambda g: g.area)
    ox, oy, yaw = pose
    w = affinity.affine_transform(best, [resolution, 0.0, 0.0, resolution, ox, oy])
    if yaw:
        w = affinity.rotate(w, yaw, origin=(ox, oy), use_radians=True)
    return w


def to_map_yaml(w: Polygon, name: str, side: float = DEFAULT_SIDE,
                sensing: float = DEFAULT_SENSING, comm: float = DEFAULT_COMM) -> str:
    """trigrid's polygon map format for W: its outline as the boundary, its holes as
    obstacles (a valid polygon's holes touch nothing but at single points)."""
    ring = [[float(x), float(y)] for x, y in list(w.exterior.coords)[:-1]]
    holes = [[[float(x), float(y)] for x, y in list(h.coords)[:-1]] for h in w.interiors]
    doc = {"name": name, "boundary": ring, "obstacles": holes, "grid": {"side": side},
           "robots": {"sensing_range": sensing, "comm_range": comm}}
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=1 << 20)


def nav2_to_map_yaml(data: dict, origin: str) -> str:
    values, res, pose = read_nav2(data, origin)
    w = free_region(values, res, pose)
    name = Path(origin.removeprefix("embedded:")).stem
    return to_map_yaml(w, name)

"""nav2 map_server maps in: every mode and negate read as map_server reads them, W equal to the
free cells cell by cell, grid edges free exactly when every cell they cross is, and bad maps
refused in one line."""

from __future__ import annotations

import math
import subprocess
from collections import deque

import numpy as np
import pytest
import yaml
from PIL import Image
from shapely.geometry import LineString, Point

from conftest import TRIGRID
from trigrid_world import engine
from trigrid_world.mapfile import MapError, load, parse
from trigrid_world.occupancy import FREE, OCCUPIED, UNKNOWN, occupancy_from_pixels
from trigrid_world.params import RunParams

T = dict(occupied_thresh=0.65, free_thresh=0.196)


def write_map(tmp_path, img: np.ndarray, name="m", image_name=None, **fields):
    image_name = image_name or f"{name}.png"
    Image.fromarray(img).save(tmp_path / image_name)
    doc = {"image": image_name, "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196} | fields
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


# ------------------------------------------------------------- pixel rules
@pytest.mark.parametrize("negate,pixel,want", [
    (False, 254, FREE), (False, 0, OCCUPIED), (False, 205, UNKNOWN), (False, 200, UNKNOWN),
    (False, 206, FREE),                       # occ = 49/255 = 0.192 < 0.196
    (False, 90, UNKNOWN), (False, 89, OCCUPIED),   # occ 165/255 = 0.647, 166/255 = 0.651
    (True, 254, OCCUPIED), (True, 0, FREE), (True, 40, FREE), (True, 60, UNKNOWN),
])
def test_trinary(negate, pixel, want):
    got = occupancy_from_pixels(np.array([[pixel]], float), "trinary", negate, **T)
    assert got[0, 0] == want


def test_trinary_averages_rgb_and_opacity():
    # mean of (254, 254, 254) free; with a transparent alpha the mean drops: unknown/occupied
    rgb = np.array([[[254, 254, 254], [254, 0, 0]]], float)
    assert occupancy_from_pixels(rgb, "trinary", False, **T).tolist() == [[FREE, OCCUPIED]]
    rgba = np.array([[[254, 254, 254, 255], [254, 254, 254, 0]]], float)
    # (3 * 254 + 0) / 4 = 190.5: occ 0.253 -> unknown
    assert occupancy_from_pixels(rgba, "trinary", False, **T).tolist() == [[FREE, UNKNOWN]]


def test_scale_interpolates_and_reads_transparency_as_unknown():
    px = np.array([[[254, 255], [0, 255], [128, 255], [254, 100]]], float)
    got = occupancy_from_pixels(px, "scale", False, **T)[0].tolist()
    occ = 1 - 128 / 255
    assert got == [FREE, OCCUPIED, round((occ - 0.196) / (0.65 - 0.196) * 100), UNKNOWN]
    grey = np.array([[128.0]])
    assert occupancy_from_pixels(grey, "scale", True, **T)[0, 0] == round(
        (128 / 255 - 0.196) / (0.65 - 0.196) * 100)


def test_raw_is_the_pixel_value_and_negate_does_not_apply():
    px = np.array([[0, 37, 100, 101, 255]], float)
    for negate in (False, True):
        got = occupancy_from_pixels(px, "raw", negate, **T)[0].tolist()
        assert got == [0, 37, 100, UNKNOWN, UNKNOWN]


# ------------------------------------------------------------- W from the cells
def largest_component(free: np.ndarray) -> set[tuple[int, int]]:
    """4-connected components by breadth-first search, the test's own."""
    seen: set[tuple[int, int]] = set()
    best: set[tuple[int, int]] = set()
    for start in zip(*np.nonzero(free), strict=True):
        if start in seen:
            continue
        comp, todo = {start}, deque([start])
        seen.add(start)
        while todo:
            r, c = todo.popleft()
            for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                if (0 <= rr < free.shape[0] and 0 <= cc < free.shape[1] and free[rr, cc]
                        and (rr, cc) not in seen):
                    seen.add((rr, cc))
                    comp.add((rr, cc))
                    todo.append((rr, cc))
        if len(comp) > len(best):
            best = comp
    return best


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("mode,negate", [("trinary", 0), ("trinary", 1), ("scale", 0),
                                         ("scale", 1), ("raw", 0)])
def test_w_is_the_largest_part_of_the_free_cells_cell_by_cell(tmp_path, seed, mode, negate):
    rng = np.random.default_rng(seed)
    h, w = 40, 60
    free = rng.random((h, w)) < 0.8
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    if mode == "raw":
        img = np.where(free, 0, 100).astype(np.uint8)
    else:
        white, black = (254, 0) if not negate else (0, 254)
        img = np.where(free, white, black).astype(np.uint8)
    path = write_map(tmp_path, img, mode=mode, negate=negate, origin=[-1.5, 2.0, 0.0])
    wmap = load(str(path))
    keep = largest_component(free)
    res, ox, oy = 0.1, -1.5, 2.0
    for r in range(h):
        for c in range(w):
            y = oy + (h - 1 - r + 0.5) * res          # image row 0 is the top
            x = ox + (c + 0.5) * res
            assert wmap.free.covers(Point(x, y)) == ((r, c) in keep), (r, c)
    assert wmap.free.area == pytest.approx(len(keep) * res * res)
    # a grid edge is in W exactly when every cell it crosses is kept
    for _ in range(300):
        a = (ox + rng.uniform(0, w * res), oy + rng.uniform(0, h * res))
        ang = rng.uniform(0, 2 * math.pi)
        b = (a[0] + 0.25 * math.cos(ang), a[1] + 0.25 * math.sin(ang))
        cells = set()
        for t in np.linspace(0, 1, 400):
            x, y = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
            cells.add((h - 1 - math.floor((y - oy) / res), math.floor((x - ox) / res)))
        assert wmap.free.covers(LineString([a, b])) == cells.issubset(keep)


def test_origin_yaw_rotates_w_about_the_origin(tmp_path):
    img = np.full((10, 20), 254, np.uint8)           # 1 m tall, 2 m wide at 0.1 m a cell
    path = write_map(tmp_path, img, origin=[1.0, 2.0, math.pi / 2])
    minx, miny, maxx, maxy = load(str(path)).free.bounds
    assert (minx, miny, maxx, maxy) == pytest.approx((0.0, 2.0, 1.0, 4.0))


def test_a_bag_holds_w_itself_so_it_reads_back_without_the_image(tmp_path):
    wmap = load("apartment")
    again = parse(wmap.text, "from a bag")
    assert again.free.symmetric_difference(wmap.free).area < 1e-9
    assert (again.side, again.sensing_range, again.comm_range) == (0.5, 0.5, 2.0)


def test_a_run_on_a_map_server_map_completes_and_reads_its_sides_from_options(tmp_path):
    img = np.full((60, 80), 254, np.uint8)
    img[:, 38:42] = 0
    img[25:35, 38:42] = 254                       # a door in the middle wall
    path = write_map(tmp_path, img)
    s = engine.run(RunParams(map=str(path), robots=3, seed=2, policy="split", side=0.6,
                             sensing_range=0.6, comm_range=1.5)).summary()
    assert s["complete"] and s["vertices"] > 20
    out = tmp_path / "show.png"
    r = subprocess.run([str(TRIGRID), "map", "show", str(path), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "grid vertices" in r.stdout and out.stat().st_size > 10_000


# ------------------------------------------------------------- bad input
BAD = {
    "threshold above 1": {"occupied_thresh": 1.5},
    "threshold below 0": {"free_thresh": -0.1},
    "free above occupied": {"free_thresh": 0.7},
    "zero resolution": {"resolution": 0},
    "negative resolution": {"resolution": -0.05},
    "bad mode": {"mode": "fancy"},
    "bad negate": {"negate": 2},
    "bad origin": {"origin": [0, 0]},
    "missing image": {"image": "nowhere.png"},
    "unknown key": {"colour": "red"},
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_map_server_maps_are_one_line_exit_2_nothing_written(tmp_path, case):
    path = write_map(tmp_path, np.full((20, 20), 254, np.uint8), **BAD[case])
    out = tmp_path / "o"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--map", str(path),
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("trigrid: ")
    assert not out.exists()


def test_other_bad_images(tmp_path):
    (tmp_path / "text.png").write_text("not an image")
    doc = {"image": "text.png", "resolution": 0.1, "origin": [0, 0, 0], "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196}
    (tmp_path / "t.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(MapError, match="cannot read image"):
        load(str(tmp_path / "t.yaml"))
    Image.new("CMYK", (8, 8)).save(tmp_path / "cmyk.jpg")
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(doc | {"image": "cmyk.jpg"}))
    with pytest.raises(MapError, match="not grayscale or RGB"):
        load(str(tmp_path / "c.yaml"))
    with pytest.raises(MapError, match="no free cell"):
        load(str(write_map(tmp_path, np.zeros((10, 10), np.uint8), name="black")))
    del doc["negate"]
    (tmp_path / "n.yaml").write_text(yaml.safe_dump(doc | {"image": "x.png"}))
    with pytest.raises(MapError, match="has no negate"):
        load(str(tmp_path / "n.yaml"))
    tiny = write_map(tmp_path, np.full((6, 6), 254, np.uint8), name="tiny")
    with pytest.raises(MapError, match="at least 10"):
        RunParams(map=str(tiny), robots=1).world_map()
    assert RunParams(map=str(tiny), robots=1, side=0.1, sensing_range=0.1,
                     comm_range=0.2).world_map().side == 0.1      # a smaller side will do

"""Time to turn a map_server map into W: a 600 x 300-cell and a 4,000 x 4,000-cell map.

    . scripts/env.sh && python bench/map_convert.py [--sizes 600x300,4000x4000] [--repeats 3]

The maps are drawn here like SLAM output: rooms behind 3-cell walls with doors, furniture,
sensor specks and unknown space around the building, at 0.05 m a cell. It prints, per size,
the median and range of the wall time of `load` (image read, per-pixel rule, W as a polygon,
its checks), W's area, its holes and the grid vertices it holds at the default side.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

from trigrid_world.mapfile import load


def floor_plan(w: int, h: int, rng: np.random.Generator) -> np.ndarray:
    img = np.full((h, w), 205, np.uint8)
    m = max(4, min(w, h) // 30)
    img[m:h - m, m:w - m] = 254
    room = max(40, min(w, h) // 6)
    for x in range(m + room, w - m, room):
        img[m:h - m, x:x + 3] = 0
        for y in range(m + room // 2, h - m, room):
            img[y:y + 18, x:x + 3] = 254                 # a door per room
    for y in range(m + room, h - m, room):
        img[y:y + 3, m:w - m] = 0
        for x in range(m + room // 2, w - m, room):
            img[y:y + 3, x:x + 18] = 254
    for _ in range(w * h // 4000):                       # furniture
        x, y = int(rng.integers(m, w - m - 20)), int(rng.integers(m, h - m - 20))
        img[y:y + int(rng.integers(5, 20)), x:x + int(rng.integers(5, 20))] = 0
    specks = rng.random(img.shape) < 0.0005
    img[specks & (img == 254)] = 0
    return img


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="600x300,4000x4000")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    rng = np.random.default_rng(5)
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes.split(","):
            w, h = (int(v) for v in size.split("x"))
            Image.fromarray(floor_plan(w, h, rng)).save(Path(tmp) / f"{size}.pgm")
            path = Path(tmp) / f"{size}.yaml"
            path.write_text(f"image: {size}.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"
                            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
            times = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                wmap = load(str(path))
                times.append(time.perf_counter() - t0)
            verts = wmap.free.area / (3 ** 0.5 / 2 * wmap.side ** 2)
            print(f"{w} x {h} cells: {statistics.median(times):6.2f} s (min {min(times):.2f}, "
                  f"max {max(times):.2f}); W {wmap.free.area:,.0f} m^2, "
                  f"{len(wmap.free.interiors)} holes, about {verts:,.0f} vertices of side "
                  f"{wmap.side:g} m", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

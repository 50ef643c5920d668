"""Draw the embedded `apartment` map in nav2 map_server format (PGM + YAML), as SLAM leaves
one: walls 15 cm thick, doors, furniture, sensor specks, unknown space outside, and a balcony
seen through a window but not reachable (the converter keeps only the part robots can reach).

    . scripts/env.sh && python scripts/make_apartment_map.py   # rewrites trigrid_world/maps/
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

RES = 0.05                      # metres per pixel
W, H = 400, 280                 # 20 m x 14 m
FREE, WALL, UNKNOWN = 254, 0, 205
OUT = Path(__file__).resolve().parents[1] / "trigrid_world" / "trigrid_world" / "maps"


def px(m: float) -> int:
    return int(round(m / RES))


def main() -> None:
    rng = np.random.default_rng(11)
    img = np.full((H, W), UNKNOWN, np.uint8)   # row 0 is the top (north) edge

    def rect(x0: float, y0: float, x1: float, y1: float, value: int) -> None:
        """Metres, y up from the bottom edge."""
        img[H - px(y1):H - px(y0), px(x0):px(x1)] = value

    rect(1.0, 1.0, 18.0, 12.0, FREE)                   # the flat's floor
    t = 0.15
    for x0, y0, x1, y1 in [(1.0 - t, 1.0 - t, 18.0 + t, 1.0), (1.0 - t, 12.0, 18.0 + t, 12.0 + t),
                           (1.0 - t, 1.0, 1.0, 12.0), (18.0, 1.0, 18.0 + t, 12.0)]:
        rect(x0, y0, x1, y1, WALL)                     # outer walls
    # inner walls: a corridor along y = 6..7.5, rooms north and south of it
    for x0, y0, x1, y1 in [(1.0, 7.5, 18.0, 7.5 + t), (1.0, 6.0 - t, 18.0, 6.0),
                           (6.0, 7.5, 6.0 + t, 12.0), (11.5, 7.5, 11.5 + t, 12.0),
                           (5.0, 1.0, 5.0 + t, 6.0), (9.0, 1.0, 9.0 + t, 6.0),
                           (14.0, 1.0, 14.0 + t, 6.0)]:
        rect(x0, y0, x1, y1, WALL)
    for x0, y0, x1, y1 in [(3.0, 7.4, 3.9, 7.8), (8.5, 7.4, 9.4, 7.8), (14.5, 7.4, 15.4, 7.8),
                           (2.5, 5.8, 3.4, 6.2), (6.5, 5.8, 7.4, 6.2), (11.0, 5.8, 11.9, 6.2),
                           (15.5, 5.8, 16.4, 6.2), (1.0 - t - 0.05, 6.2, 1.05, 7.3)]:
        rect(x0, y0, x1, y1, FREE)                     # doors, and the front door
    rect(0.2, 6.2, 0.85, 7.3, FREE)                    # a porch outside the front door
    for x0, y0, x1, y1 in [(2.0, 9.5, 4.0, 11.0), (7.0, 10.5, 9.5, 11.8), (12.5, 8.0, 13.5, 9.0),
                           (15.5, 10.0, 17.5, 11.6), (1.5, 1.5, 3.0, 3.5), (6.0, 2.0, 7.5, 3.0),
                           (10.0, 4.2, 12.5, 5.5), (15.0, 1.3, 17.6, 2.6)]:
        rect(x0, y0, x1, y1, WALL)                     # furniture
    rect(18.3, 3.0, 19.6, 9.0, FREE)                   # balcony, behind a window
    for _ in range(60):                                # sensor specks on the floor
        y, x = int(rng.integers(px(2.0), px(13.0))), int(rng.integers(px(1.2), px(17.8)))
        if img[y, x] == FREE:
            img[y, x] = WALL
    noisy = (img == FREE) & (rng.random(img.shape) < 0.02)
    img[noisy] = 235                                   # faint grey, still free (< free_thresh)
    Image.fromarray(img, mode="L").save(OUT / "apartment.pgm")
    (OUT / "apartment.yaml").write_text(
        "# nav2 map_server format: drawn by scripts/make_apartment_map.py\n"
        "image: apartment.pgm\nmode: trinary\nresolution: 0.05\norigin: [-1.0, -1.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    print(f"wrote {OUT / 'apartment.pgm'} ({W} x {H}) and {OUT / 'apartment.yaml'}")


if __name__ == "__main__":
    main()

"""Wall time of a 12-robot search per policy on a map of about 2,000 vertices.

    . scripts/env.sh && python bench/policy_speed.py [--robots 12] [--seeds 3] [--scale 1.8]
        [--map office]

A policy may cost more per step than `paper` but, taking far fewer steps, must not take longer
in wall time (issue 7). The map is --map (the embedded `office` by default) scaled by --scale
(office at 1.8: about 2,030 vertices of T^); the direct engine, one run at a time, so the
figures compare on one machine.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from trigrid_agent.policy import SEARCH_POLICIES as POLICIES
from trigrid_world import engine
from trigrid_world.mapfile import MapError, load
from trigrid_world.params import RunParams

sys.path.insert(0, str(Path(__file__).resolve().parent))
from perf import scaled_map


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=12)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--scale", type=float, default=1.8)
    ap.add_argument("--map", default="office", help="the map to scale (default office)")
    ap.add_argument("--policies", default=",".join(POLICIES))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        try:
            path = scaled_map(load(args.map), args.scale, Path(tmp))
        except MapError as exc:
            ap.error(str(exc))
        print(f"{'policy':8s} {'seed':>4s} {'|T^|':>6s} {'steps':>6s} {'search':>6s} "
              f"{'lb_ratio':>8s} {'wall s':>7s} {'ms/step':>7s}")
        walls: dict[str, list[float]] = {}
        for policy in args.policies.split(","):
            for seed in range(args.seeds):
                t0 = time.perf_counter()
                world = engine.run(RunParams(map=str(path), robots=args.robots, seed=seed,
                                             policy=policy))
                wall = time.perf_counter() - t0
                s = world.summary()
                walls.setdefault(policy, []).append(wall)
                print(f"{policy:8s} {seed:4d} {s['vertices']:6d} {world.k:6d} "
                      f"{s['search_steps']!s:>6s} {s['lb_ratio']!s:>8s} {wall:7.2f} "
                      f"{1000 * wall / world.k:7.2f}")
        base = statistics.median(walls.get("paper", [float("nan")]))
        for policy, ws in walls.items():
            print(f"median wall time {policy}: {statistics.median(ws):.2f} s "
                  f"({statistics.median(ws) / base:.2f} x paper)")


if __name__ == "__main__":
    main()

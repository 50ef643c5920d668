"""Study of Theorems 3.1 and 3.2: many random runs on random maps with obstacles.

    . scripts/env.sh && python bench/study.py --runs 1000 [--jobs 2] [--seed 0]

Each run draws a random map (random_maps.py), a team size 1..15 and a seed, runs the direct
engine, and records whether stage 1 reached one grid and stage 2 visited all of T^. Prints
the failures (expected: none) and the distribution of steps to consensus and to complete search.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def one(task: tuple[int, int, str]) -> dict:
    from trigrid_world.engine import drive
    from trigrid_world.random_maps import random_run

    base, index, policy = task
    world, robots = random_run(np.random.default_rng([base, index]), max_robots=15,
                               name=f"random-{base}-{index}", policy=policy)
    drive(world, robots)
    s = world.summary()
    return {"index": index, "robots": world.config.robots, "seed": world.config.seed,
            "vertices": s["vertices"], "consensus_steps": s["consensus_steps"],
            "search_steps": s["search_steps"], "complete": s["complete"],
            "end_reason": s["end_reason"], "map": None if s["complete"] else world.wmap.text}


def quantiles(xs: list[int]) -> str:
    if not xs:
        return "-"
    q = np.percentile(xs, [0, 25, 50, 75, 90, 100])
    return "min {:.0f}  q25 {:.0f}  median {:.0f}  q75 {:.0f}  q90 {:.0f}  max {:.0f}".format(*q)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write every run's record to this file")
    ap.add_argument("--policy", default="paper", help="stage-2 policy (default paper)")
    args = ap.parse_args()
    from trigrid_agent.policy import check

    try:
        check(args.policy)
    except ValueError as exc:
        ap.error(str(exc))
    t0 = time.monotonic()
    results = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for r in pool.map(one, [(args.seed, i, args.policy) for i in range(args.runs)],
                            chunksize=4):
            results.append(r)
            if len(results) % 25 == 0 or len(results) == args.runs:
                el = time.monotonic() - t0
                eta = el / len(results) * (args.runs - len(results))
                print(f"\r{len(results)}/{args.runs} runs, {el:.0f} s, eta {eta:.0f} s",
                      end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    failed = [r for r in results if not r["complete"]]
    print(f"policy {args.policy}, runs: {len(results)}  wall time: "
          f"{time.monotonic() - t0:.0f} s  jobs: {args.jobs}")
    print(f"failures: {len(failed)}")
    for r in failed[:10]:
        print(f"  run {r['index']}: {r['robots']} robots, seed {r['seed']}: {r['end_reason']}")
    print(f"|T^|:            {quantiles([r['vertices'] for r in results])}")
    agreed = [r["consensus_steps"] for r in results if r["consensus_steps"] is not None]
    print(f"consensus steps: {quantiles(agreed)}")
    print(f"search steps:    {quantiles([r['search_steps'] for r in results if r['complete']])}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

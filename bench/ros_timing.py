"""Wall time per step and memory per robot process of a multi-process ROS run.

    . scripts/env.sh && python bench/ros_timing.py [--robots 12] [--map paper_like] [--seed 3]
        [--robots-per-process K]

Starts `trigrid run` with one process per robot, samples the resident memory (VmRSS) of every
robot process while it runs, then reads the bag: wall time per step is the time between the
first and the last /trigrid/world_state divided by the steps between them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from trigrid_world.launcher import processes_of

sys.path.insert(0, str(Path(__file__).resolve().parent))
from perf import rss_kib

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=12)
    ap.add_argument("--map", default="paper_like")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--robots-per-process", type=int, default=1, metavar="K",
                    help="K robots in each agent process (`trigrid run --robots-per-process`)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="trigrid-bench-") as tmp:
        out = Path(tmp) / "run"
        t0 = time.monotonic()
        proc = subprocess.Popen([str(ROOT / "scripts" / "trigrid"), "run", "--map", args.map,
                                 "--robots", str(args.robots), "--seed", str(args.seed),
                                 "--out", str(out), "--quiet", "--no-plot",
                                 "--robots-per-process", str(args.robots_per_process)],
                                stdout=subprocess.PIPE, text=True)
        samples: dict[int, int] = {}
        while proc.poll() is None:
            for pid in [p for p, c in processes_of(out).items() if "agent_node" in c]:
                kib = rss_kib(pid)
                if kib:
                    samples[pid] = max(samples.get(pid, 0), kib)
            time.sleep(0.2)
        wall = time.monotonic() - t0
        summary = json.loads((out / "summary.json").read_text())
        with (out / "bag" / "trigrid_0.mcap").open("rb") as fh:
            stamps = [m.log_time for _s, c, m in make_reader(fh).iter_messages(
                topics=["/trigrid/world_state"])]
    steps = len(stamps) - 1
    per_step = (stamps[-1] - stamps[0]) / 1e9 / steps
    print(f"map {args.map}, {args.robots} robot processes, seed {args.seed}: "
          f"complete {summary['complete']}, {summary['steps']} steps")
    print(f"whole command: {wall:.1f} s wall (start-up, discovery, run, bag)")
    print(f"wall time per step: {1000 * per_step:.1f} ms (over {steps} steps)")
    if samples:
        vals = sorted(samples.values())
        print(f"peak RSS per robot process: median {statistics.median(vals) / 1024:.1f} MiB, "
              f"min {vals[0] / 1024:.1f} MiB, max {vals[-1] / 1024:.1f} MiB "
              f"({len(vals)} processes)")
        print(f"memory per robot: {sum(vals) / 1024 / args.robots:.1f} MiB "
              f"({args.robots_per_process} a process)")
    return 0 if summary["complete"] else 1


if __name__ == "__main__":
    raise SystemExit(main())

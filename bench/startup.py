"""Start-up at scale: does a run with many robot processes come up every time, and how long
until its first step?

    . scripts/env.sh && python bench/startup.py [--robots 50] [--runs 20] [--map office]
        [--max-steps 20] [--out runs/startup] [--discovery-server] [--robots-per-process K]
        [--parameter-services auto|on|off]

Each run is `trigrid run` with one process per robot, ended after --max-steps steps (the
search itself is not what is measured). Per run it reads the world's log: the seconds until
every robot had announced itself and the clock started, or which robots never came up and
what their logs said. Prints one line per run and a summary (successes, median and worst
time to the first step), and writes startup.csv in --out.
"""

from __future__ import annotations

import argparse
import csv
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
READY = re.compile(r"\[([0-9.]+)\] \[world\]: (\d+) robots ready after ([0-9.]+) s")
MISSING = re.compile(r"robots \[([0-9, ]+)\] did not come up")


def one(robots: int, map_name: str, seed: int, max_steps: int, out: Path,
        extra: tuple[str, ...] = ()) -> dict:
    started = time.time()
    t0 = time.monotonic()
    r = subprocess.run([str(ROOT / "scripts" / "trigrid"), "run", "--map", map_name,
                        "--robots", str(robots), "--seed", str(seed), "--max-steps",
                        str(max_steps), "--out", str(out), "--quiet", "--no-plot", *extra],
                       capture_output=True, text=True, timeout=900)
    wall = time.monotonic() - t0
    log = (out / "logs" / "world.log")
    text = log.read_text(errors="replace") if log.exists() else ""
    ready = READY.search(text)
    missing = MISSING.search(text)
    lost = sorted(int(x) for x in missing.group(1).split(",")) if missing else []
    empty = [i for i in lost if not robot_log(out / "logs", i).read_text().strip()]
    return {"seed": seed, "robots": robots, "ok": ready is not None and r.returncode in (0, 1),
            # from the command's start (every process started and discovered), and from the
            # world node's (the hand-shake alone)
            "first_step_s": round(float(ready.group(1)) - started, 1) if ready else None,
            "ready_s": float(ready.group(3)) if ready else None, "wall_s": round(wall, 1),
            "exit": r.returncode, "missing": " ".join(map(str, lost)),
            "missing_with_empty_log": " ".join(map(str, empty)),
            "error": (r.stderr.strip().splitlines() or [""])[-1][:200] if not ready else ""}


def robot_log(logs: Path, i: int) -> Path:
    """Robot i's log: its own, or that of the process it shares (robots_<a>-<b>.log)."""
    own = logs / f"robot_{i}.log"
    if own.exists():
        return own
    for p in logs.glob("robots_*-*.log"):
        a, b = (int(x) for x in p.stem.split("_")[1].split("-"))
        if a <= i <= b:
            return p
    return own


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--map", default="office")
    ap.add_argument("--max-steps", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--out", default="runs/startup")
    ap.add_argument("--discovery-server", action="store_true",
                    help="runs with `trigrid run --discovery-server`")
    ap.add_argument("--robots-per-process", type=int, default=1, metavar="K",
                    help="runs with `trigrid run --robots-per-process K`")
    ap.add_argument("--parameter-services", choices=("auto", "on", "off"), default="auto",
                    help="runs with `trigrid run --parameter-services ...` (robot nodes with "
                    "or without their parameter services)")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.robots < 1 or args.max_steps < 1:
        raise SystemExit("startup.py: --runs, --robots and --max-steps must be at least 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    rows = []
    for k in range(args.runs):
        seed = args.first_seed + k
        extra = (("--discovery-server",) if args.discovery_server else ()) + (
            ("--robots-per-process", str(args.robots_per_process))
            if args.robots_per_process > 1 else ()) + (
            ("--parameter-services", args.parameter_services)
            if args.parameter_services != "auto" else ())
        row = one(args.robots, args.map, seed, args.max_steps, out / f"{stamp}-s{seed}", extra)
        rows.append(row)
        print(f"run {k + 1}/{args.runs} seed {seed}: "
              + (f"first step {row['first_step_s']:.1f} s after the command started "
                 f"({row['ready_s']:.1f} s after the world did; wall {row['wall_s']} s)"
                 if row["ok"] else f"FAILED ({row['error']}; missing {row['missing']})"),
              flush=True)
    with (out / "startup.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    ok = [r["first_step_s"] for r in rows if r["ok"]]
    hand = [r["ready_s"] for r in rows if r["ok"]]
    hosting = (f"{args.robots} robots, {args.robots_per_process} a process"
               if args.robots_per_process > 1 else f"{args.robots} robot processes")
    print(f"{hosting} on {args.map}: {len(ok)}/{len(rows)} came up"
          + (f"; first step after the command started: median {statistics.median(ok):.1f} s, "
             f"worst {max(ok):.1f} s (after the world started: median "
             f"{statistics.median(hand):.1f} s, worst {max(hand):.1f} s)" if ok else ""))
    return 0 if len(ok) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())

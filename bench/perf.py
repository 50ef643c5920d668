"""Cost per step of the direct engine and of the ROS path, on one machine, in one run.

    . scripts/env.sh && python bench/perf.py [--out runs/perf] [--repeats 3] [--map office]
        [--robots 1,3,6,12,24,50] [--sizes 650,2000,6000,20000] [--steps 1000]
        [--ros 1,3,6,12] [--ros-steps 150] [--robots-per-process 1] [--policy paper]

Every figure is measured here, now, `--repeats` times (seeds 0..R-1): the median and the
spread (min-max) are printed and written. The maps are `--map` (any map `trigrid run` takes;
the embedded `office` by default) scaled to hold about the asked number of vertices, with the
map's grid side, rs and rc, so the team size and the map size vary alone.

    direct engine   ms per step and robot-steps per second (CPU time of this process)
                    against the team size on the 2,000-vertex map, and against the map
                    size at 12 robots; radio bytes per robot per step as the map grows
    ROS path        `trigrid run` with one process per robot and with --in-process:
                    wall ms per step (from the bag's world_state stamps), seconds from the
                    command's start to the first step, peak RSS per agent process (and how
                    many agent processes the run had), MCAP bytes per step; --ros '' skips
                    it; --robots-per-process K hosts K robots in each agent process (above
                    119 robot processes, K > 1)

Writes perf.csv (one row per measurement), perf.json (the medians), perf_robots.png and
perf_map.png in --out, and prints the table.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml
from mcap.reader import make_reader
from shapely import affinity

from trigrid_world import engine
from trigrid_world.launcher import processes_of
from trigrid_world.mapfile import MapError, WorldMap, load
from trigrid_world.params import RunParams

ROOT = Path(__file__).resolve().parents[1]
FIELDS = ["part", "robots", "size", "vertices", "seed", "steps", "ms_per_step", "robot_steps_per_s",
          "radio_bytes_per_robot_step", "startup_s", "rss_mib", "mcap_bytes_per_step",
          "robots_per_process", "agent_processes"]


def scaled_map(wmap: WorldMap, scale: float, directory: Path, name: str | None = None) -> Path:
    """A loaded map (any `trigrid run` takes: a trigrid or nav2 map_server file, or an
    embedded map) with W times `scale` about the origin, as a trigrid map file: its outline
    and holes scaled, the grid side, rs and rc as the map has them, so the map's size alone
    changes. Fixed starts and targets are left out: perf times a plain search from random
    starts."""
    free = affinity.scale(wmap.free, scale, scale, origin=(0.0, 0.0))
    doc = {"name": name or f"{wmap.name}_x{scale:g}",
           "boundary": [list(c) for c in free.exterior.coords[:-1]],
           "obstacles": [[list(c) for c in ring.coords[:-1]] for ring in free.interiors],
           "grid": {"side": wmap.side},
           "robots": {"sensing_range": wmap.sensing_range, "comm_range": wmap.comm_range}}
    path = directory / f"{doc['name']}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def sized_map(wmap: WorldMap, vertices: int, directory: Path) -> Path:
    """scaled_map() holding about `vertices` grid vertices: a vertex per sqrt(3)/2 side**2
    of W's area, within 2.2 % of |T^| on the shipped maps at 650 to 20,000 vertices."""
    at_scale_1 = wmap.free.area / (math.sqrt(3) / 2 * wmap.side ** 2)
    return scaled_map(wmap, math.sqrt(vertices / at_scale_1), directory,
                      f"{wmap.name}_{vertices}")


def direct(path: Path, robots: int, seed: int, steps: int, policy: str) -> dict:
    world, team = engine.build(RunParams(map=str(path), robots=robots, seed=seed, policy=policy,
                                         max_steps=steps))
    robot_steps = 0

    def count(_: object, exchange: engine.Exchange) -> None:
        nonlocal robot_steps
        robot_steps += len(exchange.replies)

    t0 = time.process_time()
    engine.drive(world, team, count)     # as run and sweep step it
    cpu = time.process_time() - t0
    s = world.summary()
    return {"steps": world.k, "ms_per_step": 1000 * cpu / world.k,
            "robot_steps_per_s": robot_steps / cpu, "vertices": s["vertices"],
            "radio_bytes_per_robot_step": s["radio_bytes_per_robot_step"]}


def rss_kib(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def ros(path: Path, robots: int, seed: int, steps: int, policy: str, in_process: bool,
        per_process: int = 1) -> dict:
    with tempfile.TemporaryDirectory(prefix="trigrid-perf-") as tmp:
        out = Path(tmp) / "run"
        cmd = [str(ROOT / "scripts" / "trigrid"), "run", "--map", str(path), "--robots",
               str(robots), "--seed", str(seed), "--policy", policy, "--max-steps", str(steps),
               "--out", str(out), "--quiet", "--no-plot"]
        k = min(per_process, robots)
        cmd += ["--in-process"] if in_process else ["--robots-per-process", str(k)] * (k > 1)
        t0 = time.time_ns()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        peak: dict[int, int] = {}
        while proc.poll() is None:
            if not in_process:
                for pid in [p for p, c in processes_of(out).items() if "agent_node" in c]:
                    kib = rss_kib(pid)
                    if kib:
                        peak[pid] = max(peak.get(pid, 0), kib)
            time.sleep(0.2)
        if proc.returncode not in (0, 1):   # 1: the search did not finish in --max-steps
            raise SystemExit(f"perf.py: {' '.join(cmd)} failed ({proc.returncode}): "
                             f"{proc.stderr.read() if proc.stderr else ''}")
        bag = out / "bag" / "trigrid_0.mcap"
        with bag.open("rb") as fh:
            stamps = [m.log_time for _s, _c, m in make_reader(fh).iter_messages(
                topics=["/trigrid/world_state"])]
        n = len(stamps) - 1
        return {"steps": n, "ms_per_step": (stamps[-1] - stamps[0]) / 1e6 / n,
                "robot_steps_per_s": robots * n / ((stamps[-1] - stamps[0]) / 1e9),
                "startup_s": (stamps[0] - t0) / 1e9,
                "rss_mib": (statistics.median(peak.values()) / 1024) if peak else None,
                "agent_processes": len(peak) if not in_process else None,
                "mcap_bytes_per_step": bag.stat().st_size / n}


def summarise(rows: list[dict], part: str, key: str, by: str) -> list[tuple[int, float, float,
                                                                             float]]:
    """(x, median, min, max) of `key` over the repeats, per value of `by`."""
    out = []
    for x in sorted({r[by] for r in rows if r["part"] == part}):
        vals = [r[key] for r in rows if r["part"] == part and r[by] == x and r[key] is not None]
        if vals:
            out.append((x, statistics.median(vals), min(vals), max(vals)))
    return out


def plot(rows: list[dict], out: Path, name: str = "office", per_process: int = 1) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    apart = "a process per robot" if per_process == 1 else f"{per_process} robots a process"
    for part, label in (("direct", "direct engine"), ("ros_processes", f"ROS, {apart}"),
                        ("ros_in_process", "ROS, in one process")):
        pts = summarise(rows, part, "ms_per_step", "robots")
        if pts:
            xs = [p[0] for p in pts]
            ax.plot(xs, [p[1] for p in pts], "o-", label=label)
            ax.fill_between(xs, [p[2] for p in pts], [p[3] for p in pts], alpha=0.2)
    ax.set_xlabel("robots")
    ax.set_ylabel("ms per step")
    ax.set_yscale("log")
    ax.set_title(f"cost of a step vs team size (2,000-vertex {name})")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "perf_robots.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    pts = summarise(rows, "direct_map", "robot_steps_per_s", "size")
    if pts:
        xs = [p[0] for p in pts]
        ax.plot(xs, [p[1] for p in pts], "o-", label="robot-steps per second")
        ax.fill_between(xs, [p[2] for p in pts], [p[3] for p in pts], alpha=0.2)
    ax.set_xscale("log")
    ax.set_xlabel(f"map size (vertices the {name} is scaled to hold)")
    ax.set_ylabel("robot-steps per second (direct, 12 robots)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "perf_map.png", dpi=110)
    plt.close(fig)


def ints(text: str) -> list[int]:
    return [int(v) for v in text.split(",") if v.strip()]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/perf")
    ap.add_argument("--map", default="office",
                    help="the map to scale to each size: a trigrid or nav2 map_server file, or an "
                         "embedded map (default office)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--robots", type=ints, default=ints("1,3,6,12,24,50"))
    ap.add_argument("--sizes", type=ints, default=ints("650,2000,6000,20000"))
    ap.add_argument("--steps", type=int, default=1000, help="steps per direct run at most")
    ap.add_argument("--ros", type=ints, default=ints("1,3,6,12"),
                    help="team sizes for the ROS path ('' to skip)")
    ap.add_argument("--ros-steps", type=int, default=150)
    ap.add_argument("--robots-per-process", type=int, default=1, metavar="K",
                    help="ROS rows: host K robots in each agent process, as trigrid run does "
                         "(1; a host reaches 119 robot processes at most)")
    ap.add_argument("--policy", default="paper")
    args = ap.parse_args()
    if args.repeats < 1 or args.steps < 1 or args.ros_steps < 2 or args.robots_per_process < 1:
        ap.error("--repeats, --steps and --robots-per-process must be at least 1, --ros-steps "
                 "at least 2")
    try:
        wmap = load(args.map)
    except MapError as exc:
        ap.error(str(exc))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []

    def note(part: str, robots: int, seed: int, r: dict) -> None:
        row = {k: None for k in FIELDS} | r | {"part": part, "robots": robots, "seed": seed}
        rows.append(row)
        print(f"  {part:15s} n={robots:3d} |T^|={row['vertices'] or '-'!s:>6s} seed {seed}: "
              f"{row['ms_per_step']:8.2f} ms/step {row['robot_steps_per_s']:9.0f} robot-steps/s",
              file=sys.stderr, flush=True)

    with tempfile.TemporaryDirectory(prefix="trigrid-perf-maps-") as tmp:
        maps = {v: sized_map(wmap, v, Path(tmp)) for v in sorted(set(args.sizes) | {2000})}
        for n in args.robots:
            for seed in range(args.repeats):
                note("direct", n, seed, direct(maps[2000], n, seed, args.steps, args.policy))
        for v in args.sizes:
            for seed in range(args.repeats):
                r = direct(maps[v], 12, seed, args.steps, args.policy)
                note("direct_map", 12, seed, r | {"size": v})
        for n in args.ros:
            for seed in range(args.repeats):
                for part, inproc in (("ros_processes", False), ("ros_in_process", True)):
                    r = ros(maps[2000], n, seed, args.ros_steps, args.policy, inproc,
                            args.robots_per_process)
                    k = None if inproc else min(args.robots_per_process, n)
                    note(part, n, seed, r | {"vertices": None, "robots_per_process": k})
    with (out / "perf.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    medians: dict[str, dict] = {}
    print(f"{'part':15s} {'robots':>6s} {'|T^|':>6s} {'ms/step (min-max)':>22s} "
          f"{'robot-steps/s':>13s} {'B/robot/step':>12s} {'start s':>7s} {'RSS MiB':>7s} "
          f"{'MCAP B/step':>11s}")
    for part, by in (("direct", "robots"), ("direct_map", "size"),
                     ("ros_processes", "robots"), ("ros_in_process", "robots")):
        for x, med, lo, hi in summarise(rows, part, "ms_per_step", by):
            sel = [r for r in rows if r["part"] == part and r[by] == x]

            def med_of(key: str, sel: list[dict] = sel) -> float | None:
                vals = [r[key] for r in sel if r[key] is not None]
                return statistics.median(vals) if vals else None

            m = {k: med_of(k) for k in ("robot_steps_per_s", "radio_bytes_per_robot_step",
                                         "startup_s", "rss_mib", "mcap_bytes_per_step",
                                         "vertices")}
            medians[f"{part}/{x}"] = m | {"ms_per_step": med, "ms_min": lo, "ms_max": hi,
                                          "robots": sel[0]["robots"]}

            def f(v: float | None, fmt: str) -> str:
                return format(v, fmt) if v is not None else "-"

            print(f"{part:15s} {sel[0]['robots']:6d} {f(m['vertices'], '6.0f')} "
                  f"{med:9.2f} ({lo:.2f}-{hi:.2f}) {f(m['robot_steps_per_s'], '13.0f')} "
                  f"{f(m['radio_bytes_per_robot_step'], '12.0f')} {f(m['startup_s'], '7.1f')} "
                  f"{f(m['rss_mib'], '7.1f')} {f(m['mcap_bytes_per_step'], '11.0f')}")
    (out / "perf.json").write_text(json.dumps({"args": vars(args), "medians": medians},
                                              indent=1))
    plot(rows, out, wmap.name, args.robots_per_process)
    print(f"wrote {out}/perf.csv, perf.json, perf_robots.png, perf_map.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

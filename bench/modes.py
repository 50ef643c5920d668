"""Patrol and target search: the figures behind the README's tables (issue 10).

    . scripts/env.sh && python bench/modes.py [--out runs/modes] [--maps office,random-4]
        [--robots 12] [--seeds 10] [--target-robots 2,4,8,12] [--targets 5] [--jobs 2]

patrol    per map and patrol policy (random, conscientious, cycle), n = --robots, each seed
          one direct run over the default window (20 ceil(|T^|/n) steps after first
          coverage): the median and range of the average and worst idleness per |T^|/n;
          and a yardstick, unlimited-radio: cycle from the same starts with a radio that
          reaches every robot (what the radio's range costs the patrol).
targets   per map, search policy (paper, split) and n in --target-robots: the median stage-2
          steps until all --targets targets were found and until every robot knew, and the
          ratio of the first to the median complete search of the same seeds and policy.

Writes patrol.csv and targets.csv (one raw row per run, from `trigrid sweep`'s columns) and
modes.md (both tables) in --out, and prints the tables. Maps: every embedded map plus
random-4 and random-5 (drawn as bench/policies.py draws them, written to --out/maps/).
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
from dataclasses import replace
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

PATROL_POLICIES = ("random", "conscientious", "cycle")
UNLIMITED = "unlimited-radio"  # cycle from the same starts, with a radio that reaches everyone
TARGET_POLICIES = ("paper", "split")


def _keyed(specs: dict[str, str], params: list, jobs: int, quiet: bool,
           one=None) -> list[dict]:
    """One direct run per RunParams (by `one`, a sweep's run by default), each row tagged
    with its map's name."""
    from trigrid_tools.sweep import one_run, run_pool

    names = {spec: name for name, spec in specs.items()}
    rows = run_pool(partial(_tagged, one=one or partial(one_run, engine="direct")), params,
                    jobs, len(params), 0, quiet)
    return [r | {"map": names[r.pop("spec")]} for r in rows]


def _tagged(params, one) -> dict:
    return one(params) | {"spec": params.map, "mode": params.mode, "targets": params.targets}


def unlimited_radio(params) -> dict:
    """A patrol row of `cycle` with a radio that reaches every robot, from the starts the
    map's rc gives (`engine.build`): what the radio's range costs the patrol."""
    from trigrid_tools.sweep import summary_row
    from trigrid_world import engine

    s = engine.drive(*engine.build(params, unlimited_radio=True)).summary()
    return summary_row(params, s, UNLIMITED)


def _write(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _num(rows: list[dict], key: str) -> list[float]:
    return [float(r[key]) for r in rows if r.get(key) not in (None, "")]


def patrol_table(rows: list[dict], maps: list[str], n: int) -> str:
    out = [f"Patrol at n = {n}: idleness per |T^|/n over 20 ceil(|T^|/n) steps after first "
           "coverage, median [min-max] of the seeds (reference: n robots evenly spaced on a "
           "Hamiltonian cycle, 0.5 and 1.0)", "",
           "| map | policy | seeds | average | worst |", "|---|---|---:|---:|---:|"]
    for m in maps:
        for p in (*PATROL_POLICIES, UNLIMITED):
            sel = [r for r in rows if r["map"] == m and r["policy"] == p]
            avg, worst = _num(sel, "idleness_average_norm"), _num(sel, "idleness_worst_norm")
            if not avg:
                continue
            out.append(f"| {m} | {p} | {len(sel)} | {statistics.median(avg):.2f} "
                       f"[{min(avg):.2f}-{max(avg):.2f}] | {statistics.median(worst):.2f} "
                       f"[{min(worst):.2f}-{max(worst):.2f}] |")
    return "\n".join(out)


def targets_table(rows: list[dict], maps: list[str], counts: list[int], k: int) -> str:
    out = [f"Target search for {k} targets: median stage-2 steps until all were found and "
           "until every robot knew, and the ratio of the first to the median complete "
           "search (same seeds, same policy)", "",
           "| map | policy | n | all found | all known | complete search | found / search |",
           "|---|---|---:|---:|---:|---:|---:|"]
    for m in maps:
        for p in TARGET_POLICIES:
            for n in counts:
                sel = [r for r in rows if r["map"] == m and r["policy"] == p
                       and int(r["robots"]) == n]
                hunt = [r for r in sel if int(r["targets"])]
                plain = [r for r in sel if not int(r["targets"])]
                found, known = _num(hunt, "targets_found_steps"), _num(hunt, "targets_known_steps")
                full = _num([r for r in plain if r["complete"] in (True, "True")],
                            "search_steps")
                if not found or not full:
                    continue
                f, s = statistics.median(found), statistics.median(full)
                kn = f"{statistics.median(known):.0f}" if known else "-"
                out.append(f"| {m} | {p} | {n} | {f:.0f} | {kn} | {s:.0f} | {f / s:.2f} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    from policies import csv_list, prepare_maps

    from trigrid_tools.sweep import default_jobs
    from trigrid_world.mapfile import embedded_maps
    from trigrid_world.params import RunParams

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/modes", help="output directory (runs/modes)")
    ap.add_argument("--maps", help="comma-separated: embedded names, random-K, map files "
                    "(default: every embedded map, random-4, random-5)")
    ap.add_argument("--robots", type=int, default=12, help="patrol team size (12)")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per cell (10)")
    ap.add_argument("--target-robots", default="2,4,8,12", help="target-search team sizes")
    ap.add_argument("--targets", type=int, default=5, help="targets per search (5)")
    ap.add_argument("--skip", choices=["patrol", "targets"], help="leave one part out")
    ap.add_argument("--jobs", type=int, default=default_jobs(), help="worker processes")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.robots < 1 or args.targets < 1:
        raise SystemExit("modes.py: --seeds, --robots and --targets must be at least 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = csv_list(args.maps) if args.maps else embedded_maps() + ["random-4", "random-5"]
    specs = prepare_maps(names, out)
    maps = list(specs)
    seeds = range(args.seeds)
    md = []
    if args.skip != "patrol":
        params = [RunParams(map=specs[m], robots=args.robots, seed=s, policy=p, mode="patrol")
                  for m in maps for p in PATROL_POLICIES for s in seeds]
        rows = _keyed(specs, params, args.jobs, args.quiet)
        rows += _keyed(specs, [p for p in params if p.policy == "cycle"], args.jobs,
                       args.quiet, one=unlimited_radio)
        _write(out / "patrol.csv", rows)
        md.append(patrol_table(rows, maps, args.robots))
    if args.skip != "targets":
        counts = sorted(set(csv_list(args.target_robots, int)))
        base = [RunParams(map=specs[m], robots=n, seed=s, policy=p)
                for m in maps for p in TARGET_POLICIES for n in counts for s in seeds]
        params = base + [replace(b, targets=args.targets) for b in base]
        rows = _keyed(specs, params, args.jobs, args.quiet)
        _write(out / "targets.csv", rows)
        md.append(targets_table(rows, maps, counts, args.targets))
    text = "\n\n".join(md) + "\n"
    (out / "modes.md").write_text(text)
    print(text)
    print(f"wrote {out / 'modes.md'} and the raw rows beside it")
    return 0


if __name__ == "__main__":
    sys.exit(main())

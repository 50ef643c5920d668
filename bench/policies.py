"""Every stage-2 policy against the lower bound, over every shipped map plus random maps.

    . scripts/env.sh && python bench/policies.py [--out runs/policies] [--jobs 2]
        [--maps corridors,random-1] [--robots 1,2,4] [--seeds 5] [--policies paper,nearest]

For each map x team size n x policy it runs the same seeds with the direct engine (the same
starts for every policy: stage 1 does not depend on the policy) and writes, in --out:

    runs.csv       one raw row per run, appended as runs finish: a rerun resumes
    policies.csv   per map, n, policy: runs, completed, median search_steps, median lb_ratio,
                   and the ratio of the median search_steps to paper's
    policies.md    the same as a Markdown table (rows map x n, a column group per policy),
                   then per policy the worst median lb_ratio at n = 12 and the cells where
                   its median is worse than paper's (the issue's targets)
    policies.png   per map, median lb_ratio against n, one line per policy
    maps/          the random maps' YAML, so the figures can be reproduced without this script

Beside the policies, every table has three yardsticks that are not policies. `omniscient`:
the steps of a plan that knows T^ and every robot's vertex at the first stage-2 step and has
no radio limit (trigrid_tools/omniscient.py: one closed walk cut into n pieces). The lower
bound is out of reach even for it; how far above it that plan lands says how much of a
policy's lb_ratio any team would pay. `central`: a planner that knows nothing in advance but
everything any robot has sensed, at once, and moves every robot to its own frontier vertex
(trigrid_tools/central.py, greedy). What lies between it and a policy is the price of
knowing only what neighbours within rc said; what lies between it and `omniscient`, the
price of finding the map by walking it. `unlimited-radio`: `split` itself, from the same
starts, with a radio that reaches every robot (stage 1 included); what lies between it and
`split` is what the radio's range costs.

An incomplete run (max_steps reached) counts as infinitely long in the medians, so a policy
that fails often cannot look good; cells whose median is incomplete show as "inc.".
Defaults: every embedded map and random-1..3, n in {1, 2, 4, 8, 12, 16, 20}, 20 seeds, every
registered policy; about 30 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from trigrid_world.params import RunParams

ROBOTS = (1, 2, 4, 8, 12, 16, 20)
RANDOM_MAPS = ("random-1", "random-2", "random-3")
FIT = max(ROBOTS)  # random-K holds this many robots whatever --robots says: one map per K
COLUMNS = ["map", "policy", "robots", "seed", "vertices", "consensus_steps", "search_steps",
           "complete", "lower_bound", "lb_ratio", "radio_bytes_per_robot_step", "end_reason",
           "wall_time_s"]
SKIPPED = "skipped: "  # end_reason of a team that cannot be placed on the map
OMNISCIENT = "omniscient"  # the reference column: a plan that knows T^ (trigrid_tools.omniscient)
CENTRAL = "central"  # and one that knows what any robot sensed, at once (trigrid_tools.central)
UNLIMITED = "unlimited-radio"  # and split with a radio that reaches every robot
YARDSTICKS = (CENTRAL, OMNISCIENT, UNLIMITED)


# ------------------------------------------------------------------- maps
def random_map_yaml(name: str, fit: int = FIT) -> str:
    """random-K: the first map drawn from seed K that holds `fit` robots, as YAML text.

    Drawn with random_maps.random_map_text (through random_map, which redraws invalid ones),
    so the same K always gives the same map.
    """
    from trigrid_world.mapfile import MapError
    from trigrid_world.random_maps import random_map
    from trigrid_world.world import World, WorldConfig

    rng = np.random.default_rng([int(name.split("-", 1)[1]), 7])
    for _ in range(1000):
        wmap = random_map(rng, name)
        try:
            World(wmap, WorldConfig(robots=fit, seed=0))
        except MapError:
            continue
        return wmap.text
    raise SystemExit(f"no random map {name} holds {fit} robots")


def prepare_maps(names: list[str], out: Path) -> dict[str, str]:
    """name -> what RunParams.map takes; random maps are written to out/maps/ (and kept)."""
    from trigrid_world.mapfile import embedded_maps

    specs = {}
    for name in names:
        if name in embedded_maps():
            specs[name] = name
        elif name.startswith("random-") and name[7:].isdigit():
            path = out / "maps" / f"{name}.yaml"
            if not path.exists():
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(random_map_yaml(name))
            specs[name] = str(path)
        elif Path(name).is_file():
            specs[Path(name).stem] = str(Path(name).resolve())
        else:
            raise SystemExit(f"unknown map {name!r}: give one of {', '.join(embedded_maps())}, "
                             "random-K, or a map YAML file")
    return specs


def map_digest(spec: str) -> str:
    from trigrid_world.mapfile import resolve

    return hashlib.sha256(resolve(spec)[0].encode()).hexdigest()[:16]


# ------------------------------------------------------------------- runs
def one(task: tuple[str, str, str, int, int, int]) -> dict:
    from trigrid_world import engine
    from trigrid_world.mapfile import MapError
    from trigrid_world.params import RunParams

    name, spec, policy, n, seed, max_steps = task
    row: dict = {"map": name, "policy": policy, "robots": n, "seed": seed}
    t0 = time.monotonic()
    try:
        if policy in YARDSTICKS:
            s = yardstick(RunParams(map=spec, robots=n, seed=seed, max_steps=max_steps), policy)
        else:
            s = engine.run(RunParams(map=spec, robots=n, seed=seed, policy=policy,
                                     max_steps=max_steps)).summary()
    except MapError as exc:
        return row | {"complete": False, "end_reason": SKIPPED + str(exc)}
    return row | {k: s.get(k) for k in COLUMNS[4:-1]} | {
        "wall_time_s": round(time.monotonic() - t0, 3)}


def yardstick(params: RunParams, which: str) -> dict:
    """A reference row: stage 1 as in every run (it does not depend on the policy), then,
    from the robots' vertices of T^, `omniscient.cover_steps` (a plan that knows T^) or
    `central.search_steps` (a central planner that knows what any robot sensed)."""
    from trigrid_tools import central
    from trigrid_tools.omniscient import cover_steps, edge_masks
    from trigrid_world import engine
    from trigrid_world.world import lb_ratio

    if which == UNLIMITED:
        return unlimited_radio(params)
    world, _ = engine.through_stage1(params)
    if not world.vertices:
        return {"complete": False, "end_reason": world.end_reason}
    masks = edge_masks(world.wmap, world.reference, world.vertices)
    if which == OMNISCIENT:
        steps = cover_steps(masks, world.search_starts)
    else:
        sensed = central.sensed_sets(world.reference, world.vertices, world.sensing_reach)
        steps = central.search_steps(masks, world.search_starts, sensed, params.max_steps)
    if steps is None:
        return {"vertices": len(world.vertices), "complete": False, "end_reason": "max_steps"}
    return {"vertices": len(world.vertices), "consensus_steps": world.consensus_steps,
            "search_steps": steps, "complete": True, "lower_bound": world.lower_bound,
            "lb_ratio": lb_ratio(steps, world.lower_bound), "end_reason": "reference"}


def unlimited_radio(params: RunParams) -> dict:
    """`split`'s run from the starts the map's rc gives (as every column's), but with a radio
    that reaches every robot from every point of the map (`engine.build`)."""
    from dataclasses import replace

    from trigrid_world import engine

    return engine.drive(*engine.build(replace(params, policy="split"),
                                      unlimited_radio=True)).summary()


def run_all(tasks: list[tuple], csv_path: Path, jobs: int, quiet: bool) -> tuple[list[dict], int]:
    """Run the tasks not yet in csv_path; (every row there, how many were run now)."""
    from trigrid_tools.sweep import SweepError, read_rows, run_pool

    try:
        rows = read_rows(csv_path, COLUMNS)
    except SweepError as exc:
        raise SystemExit(str(exc)) from None
    done = {(r["map"], r["policy"], int(r["robots"]), int(r["seed"])) for r in rows}
    todo = [t for t in tasks if (t[0], t[2], t[3], t[4]) not in done]
    new = not csv_path.exists() or csv_path.stat().st_size == 0
    with csv_path.open("a", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        if new:
            writer.writeheader()
        for row in run_pool(one, todo, jobs, len(tasks), len(tasks) - len(todo), quiet,
                            every=10.0):
            writer.writerow(row)
            fh.flush()
            rows.append({k: "" if row.get(k) is None else str(row[k]) for k in COLUMNS})
    return rows, len(todo)


# ---------------------------------------------------------------- figures
def median(values: list[float]) -> float:
    return float(np.median(values)) if values else math.nan


def cells(rows: list[dict], maps: list[str], robots: list[int],
          policies: list[str]) -> list[dict]:
    """One record per map x n x policy: medians, incomplete runs counted as infinite."""
    out = []
    for m in maps:
        for n in robots:
            paper = None
            for p in ["paper", *[q for q in policies if q != "paper"]]:
                sel = [r for r in rows if r["map"] == m and r["policy"] == p
                       and int(r["robots"]) == n and not r["end_reason"].startswith(SKIPPED)]
                ok = [r for r in sel if r["complete"] == "True"]
                inf = [math.inf] * (len(sel) - len(ok))
                steps = median([float(r["search_steps"]) for r in ok] + inf)
                ratio = median([float(r["lb_ratio"]) for r in ok if r["lb_ratio"]] + inf)
                if p == "paper":
                    paper = steps
                if p not in policies:
                    continue
                vs = steps / paper if paper and math.isfinite(paper) and sel else math.nan
                out.append({"map": m, "robots": n, "policy": p, "runs": len(sel),
                            "complete": len(ok), "median_search_steps": steps,
                            "median_lb_ratio": ratio, "steps_vs_paper": vs})
    return out


def fmt(x: float, digits: int = 0) -> str:
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inc."
    return f"{x:.{digits}f}"


def write_csv(table: list[dict], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(table[0]))
        w.writeheader()
        for c in table:
            w.writerow(c | {k: ("" if math.isnan(v) else v) for k, v in c.items()
                            if isinstance(v, float)})


def markdown(table: list[dict], policies: list[str], seeds: int) -> str:
    head = ["map", "n"]
    for p in policies:
        head += [f"{p} steps", f"{p} lb_ratio"] + ([f"{p} ÷ paper"] if p != "paper" else [])
    lines = [f"Median stage-2 steps, median lb_ratio (search_steps / lower bound) and the ratio "
             f"of median steps to paper's; {seeds} seeds per cell, the same for every policy. "
             f"`{OMNISCIENT}` and `{CENTRAL}` are no policies but yardsticks: `{OMNISCIENT}` "
             "is a plan that knows T^ and where every robot stands (one closed walk cut into "
             f"n pieces), what any team needs; `{CENTRAL}` knows only what the team has "
             "sensed so far, but all of it at once, and sends every robot to its own frontier "
             "vertex (greedy), what a team that finds the map as it walks needs; "
             f"`{UNLIMITED}` is `split` from the same starts with a radio that reaches every "
             "robot: what the radio's range costs.",
             "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    keys = sorted({(c["map"], c["robots"]) for c in table},
                  key=lambda k: (list(dict.fromkeys(c["map"] for c in table)).index(k[0]), k[1]))
    by = {(c["map"], c["robots"], c["policy"]): c for c in table}
    for m, n in keys:
        row = [m, str(n)]
        for p in policies:
            c = by.get((m, n, p))
            if c is None or not c["runs"]:
                row += ["-", "-"] + (["-"] if p != "paper" else [])
                continue
            row += [fmt(c["median_search_steps"]), fmt(c["median_lb_ratio"], 2)]
            if p != "paper":
                row.append(fmt(c["steps_vs_paper"], 2))
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "| policy | worst median lb_ratio at n = 12 (map) | cells slower than paper |",
              "|---|---|---|"]
    for p in policies:
        mine = [c for c in table if c["policy"] == p and c["runs"]]
        at12 = [c for c in mine if c["robots"] == 12]
        worst = max(at12, key=lambda c: c["median_lb_ratio"], default=None)
        slower = [f"{c['map']} n={c['robots']}" for c in mine
                  if p != "paper" and c["steps_vs_paper"] > 1]
        lines.append(f"| {p} | "
                     + (f"{fmt(worst['median_lb_ratio'], 2)} ({worst['map']})" if worst else "-")
                     + f" | {', '.join(slower) if slower else 'none'} |")
    return "\n".join(lines) + "\n"


def picture(table: list[dict], maps: list[str], policies: list[str], path: Path) -> Path:
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(3, len(maps))
    rows = -(-len(maps) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.6 * rows), squeeze=False,
                             constrained_layout=True, sharey=True)
    for ax, m in zip(axes.ravel(), maps, strict=False):
        for j, p in enumerate(policies):
            mine = sorted((c for c in table if c["map"] == m and c["policy"] == p and c["runs"]),
                          key=lambda c: c["robots"])
            ys = [c["median_lb_ratio"] if math.isfinite(c["median_lb_ratio"]) else np.nan
                  for c in mine]
            style = (dict(color="black", ls=":", marker="s", label="omniscient (knows T^)")
                     if p == OMNISCIENT else
                     dict(color="dimgray", ls="-.", marker="^",
                          label="central (knows what any robot sensed)")
                     if p == CENTRAL else
                     dict(color="darkgray", ls="--", marker="v",
                          label="split, a radio that reaches every robot")
                     if p == UNLIMITED else
                     dict(color=plt.get_cmap("tab10")(j % 10), marker="o", label=p))
            ax.plot([c["robots"] for c in mine], ys, ms=3, **style)
        ax.axhline(1.0, color="black", lw=0.8, ls="--")
        ax.axhline(2.0, color="gray", lw=0.6, ls=":")
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.set_xticks(sorted({c["robots"] for c in table}))
        ax.set_title(m, fontsize=10)
        ax.set_xlabel("robots n")
        ax.grid(alpha=0.3, which="both")
    for ax in axes[:, 0]:
        ax.set_ylabel("median search steps / lower bound")
    for ax in axes.ravel()[len(maps):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Policies against the lower bound (dashed: the bound, dotted: 2x)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ------------------------------------------------------------------- main
def csv_list(text: str, cast=str) -> list:
    return [cast(x.strip()) for x in text.split(",") if x.strip()]


def main(argv: list[str] | None = None) -> int:
    from trigrid_agent.policy import SEARCH_POLICIES as POLICIES
    from trigrid_agent.policy import check
    from trigrid_tools.sweep import default_jobs
    from trigrid_world.mapfile import embedded_maps

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/policies", help="output directory (runs/policies)")
    ap.add_argument("--maps", help="comma-separated: embedded names, random-K, map files "
                    f"(default: {','.join(embedded_maps() + list(RANDOM_MAPS))})")
    ap.add_argument("--robots", default=",".join(map(str, ROBOTS)),
                    help="comma-separated team sizes (1,2,4,8,12,16,20)")
    ap.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 per cell (20)")
    ap.add_argument("--policies", default=",".join(POLICIES),
                    help=f"comma-separated, of {', '.join(POLICIES)} (all)")
    ap.add_argument("--max-steps", type=int, default=20000, help="per run (20000)")
    ap.add_argument("--jobs", type=int, default=default_jobs(), help="worker processes (cores)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    try:
        policies = [check(p, "search") for p in csv_list(args.policies)]
        robots = sorted(set(csv_list(args.robots, int)))
    except ValueError as exc:
        raise SystemExit(f"policies.py: {exc}") from None
    if not policies or not robots or min(robots) < 1 or args.seeds < 1:
        raise SystemExit("policies.py: give at least one policy, positive team sizes, seeds >= 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = csv_list(args.maps) if args.maps else embedded_maps() + list(RANDOM_MAPS)
    specs = prepare_maps(names, out)
    # the rows stay valid only for the same maps and max_steps
    meta_path = out / "bench.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {"maps": {}}
    if meta.setdefault("max_steps", args.max_steps) != args.max_steps:
        raise SystemExit(f"policies.py: {out} was run with --max-steps {meta['max_steps']}: "
                         "choose another --out")
    for name, spec in specs.items():
        digest = map_digest(spec)
        if meta["maps"].setdefault(name, digest) != digest:
            raise SystemExit(f"policies.py: map {name} is not the one {out}/runs.csv was run "
                             "on: choose another --out")
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    # paper's cells are the yardstick: run them even when not asked to compare against
    run_policies = policies if "paper" in policies else ["paper", *policies]
    policies = [*policies, *YARDSTICKS]
    tasks = [(name, spec, p, n, s, args.max_steps) for n in robots for name, spec in specs.items()
             for p in [*run_policies, *YARDSTICKS] for s in range(args.seeds)]
    t0 = time.monotonic()
    rows, ran = run_all(tasks, out / "runs.csv", args.jobs, args.quiet)
    table = cells(rows, list(specs), robots, policies)
    write_csv(table, out / "policies.csv")
    md = markdown(table, policies, args.seeds)
    (out / "policies.md").write_text(md)
    png = picture(table, list(specs), policies, out / "policies.png")
    print(md)
    print(f"{len(tasks)} runs, {ran} of them now ({time.monotonic() - t0:.0f} s); wrote "
          f"{out / 'runs.csv'}, "
          f"{out / 'policies.csv'}, {out / 'policies.md'} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

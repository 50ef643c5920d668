"""`trigrid sweep`: many runs over robot counts x seeds on one map (the paper's Fig. 4).

Rows go to sweep.csv as they finish, so an interrupted sweep resumes where it stopped: a rerun
with the same arguments skips the rows already there. Runs are spread over worker processes.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, replace
from pathlib import Path

import yaml

from .params import RunParams

COLUMNS = ["robots", "seed", "policy", "vertices", "consensus_steps", "search_steps", "complete"]


class SweepError(ValueError):
    pass


def one_run(params: RunParams, engine: str) -> dict:
    if engine == "direct":
        from . import engine as direct

        s = direct.run(params).summary()
    else:
        with tempfile.TemporaryDirectory(prefix="trigrid-sweep-") as tmp:
            out = Path(tmp) / "run"
            cmd = [sys.executable, "-m", "trigrid_world.cli", "run", "--in-process", "--quiet",
                   "--out", str(out), "--params-file", str(Path(tmp) / "p.yaml")]
            (Path(tmp) / "p.yaml").write_text(yaml.safe_dump(asdict(params)))
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
            if r.returncode not in (0, 1) or not (out / "summary.json").exists():
                raise SweepError(f"run failed: {r.stderr.strip().splitlines()[-1:]}")
            s = json.loads((out / "summary.json").read_text())
    return {"robots": params.robots, "seed": params.seed, "policy": params.policy,
            "vertices": s["vertices"], "consensus_steps": s["consensus_steps"],
            "search_steps": s["search_steps"], "complete": s["complete"]}


def _bar(done: int, total: int, started: float, skipped: int) -> str:
    width = 30
    frac = done / total if total else 1.0
    fill = int(width * frac)
    el = time.monotonic() - started
    ran = done - skipped
    eta = el / ran * (total - done) if ran else 0.0
    return (f"\r[{'#' * fill}{'.' * (width - fill)}] {done}/{total} runs "
            f"{el:5.0f} s elapsed, eta {eta:5.0f} s")


def sweep(base: RunParams, robot_counts: list[int], trials: int, out: Path, engine: str,
          jobs: int, first_seed: int = 0, quiet: bool = False) -> list[dict]:
    if not robot_counts or min(robot_counts) < 1:
        raise SweepError("--robots needs a list of positive counts, e.g. 1,2,3,4")
    if trials < 1:
        raise SweepError("--trials must be at least 1")
    out.mkdir(parents=True, exist_ok=True)
    meta = {"map": base.map, "policy": base.policy, "engine": engine,
            "params": json.loads(replace(base, robots=0, seed=0).to_json())}
    meta_path = out / "sweep.json"
    if meta_path.exists() and json.loads(meta_path.read_text()) != meta:
        raise SweepError(f"{out} holds a sweep with other parameters (see {meta_path}): "
                         "choose another --out")
    meta_path.write_text(json.dumps(meta, indent=2))
    csv_path = out / "sweep.csv"
    rows: list[dict] = []
    if csv_path.exists():
        with csv_path.open() as fh:
            rows = list(csv.DictReader(fh))
    done = {(int(r["robots"]), int(r["seed"])) for r in rows}
    tasks = [(n, s) for n in robot_counts for s in range(first_seed, first_seed + trials)]
    todo = [t for t in tasks if t not in done]
    new_file = not csv_path.exists()
    started = time.monotonic()
    total, skipped = len(tasks), len(tasks) - len(todo)
    finished = skipped
    tty = sys.stderr.isatty()
    shown = 0.0
    with csv_path.open("a", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        if new_file:
            writer.writeheader()
        with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
            pending: set[Future] = set()
            queue = list(todo)
            while queue or pending:
                while queue and len(pending) < 2 * max(1, jobs):
                    n, s = queue.pop(0)
                    pending.add(pool.submit(one_run, replace(base, robots=n, seed=s), engine))
                fin, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in fin:
                    row = f.result()
                    writer.writerow(row)
                    fh.flush()
                    rows.append({k: str(v) for k, v in row.items()})
                    finished += 1
                now = time.monotonic()
                if not quiet and (tty or now - shown > 5.0 or finished == total):
                    shown = now
                    line = _bar(finished, total, started, skipped)
                    sys.stderr.write(line if tty else line.lstrip("\r") + "\n")
                    sys.stderr.flush()
    if not quiet and tty:
        sys.stderr.write("\n")
    wanted = {(n, s) for n, s in tasks}
    return [r for r in rows if (int(r["robots"]), int(r["seed"])) in wanted]


def table(rows: list[dict]) -> str:
    import numpy as np

    lines = ["robots  runs  complete  median  q25     q75     (search steps)"]
    for n in sorted({int(r["robots"]) for r in rows}):
        sel = [r for r in rows if int(r["robots"]) == n]
        ok = [int(r["search_steps"]) for r in sel if r["complete"] in ("True", "true", True)]
        q = np.percentile(ok, [50, 25, 75]) if ok else [float("nan")] * 3
        lines.append(f"{n:6d}  {len(sel):4d}  {len(ok):8d}  {q[0]:6.0f}  {q[1]:6.0f}  {q[2]:6.0f}")
    return "\n".join(lines)


def default_jobs() -> int:
    return max(1, min(len(os.sched_getaffinity(0)), 8))

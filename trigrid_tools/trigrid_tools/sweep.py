"""`trigrid sweep`: many runs over policies x robot counts x seeds on one map (Fig. 4).

Rows go to sweep.csv as they finish, keyed by (policy, robots, seed), so an interrupted sweep
resumes where it stopped and a rerun with more policies, counts or seeds runs only the new
rows. Every policy gets the same seeds, so they are compared on the same starts. Runs are
spread over worker processes, or over the workers of a Dask distributed cluster
(`--cluster ADDRESS`).
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, replace
from functools import partial
from pathlib import Path
from typing import Any

import yaml

from trigrid_world.params import RunParams

COLUMNS = ["robots", "seed", "policy", "vertices", "consensus_steps", "search_steps", "complete",
           "lower_bound", "lb_ratio", "radio_bytes_per_robot_step",
           # patrol runs (empty otherwise): idleness per |T^|/n over the window
           "idleness_average_norm", "idleness_worst_norm",
           # target searches (empty otherwise): stage-2 steps until the last target was found,
           # and until every live robot knew all of them
           "targets_found_steps", "targets_known_steps"]
SWEEP_MODES = ("search", "patrol", "targets")  # targets: a search for --targets N targets
Key = tuple[str, int, int]  # (policy, robots, seed)


class SweepError(ValueError):
    pass


def one_run(params: RunParams, engine: str) -> dict:
    if engine == "direct":
        from trigrid_world import engine as direct

        s = direct.run(params).summary()
    else:
        with tempfile.TemporaryDirectory(prefix="trigrid-sweep-") as tmp:
            out = Path(tmp) / "run"
            cmd = [sys.executable, "-m", "trigrid_tools.cli", "run", "--in-process", "--quiet",
                   "--out", str(out), "--params-file", str(Path(tmp) / "p.yaml")]
            (Path(tmp) / "p.yaml").write_text(yaml.safe_dump(asdict(params)))
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
            if r.returncode not in (0, 1) or not (out / "summary.json").exists():
                raise SweepError(f"run failed: {r.stderr.strip().splitlines()[-1:]}")
            s = json.loads((out / "summary.json").read_text())
    return summary_row(params, s)


def summary_row(params: RunParams, summary: dict, policy: str | None = None) -> dict:
    """A sweep row (COLUMNS) from a run's summary; `policy` names the row otherwise than the
    run's own policy (a bench's yardstick)."""
    return {"robots": params.robots, "seed": params.seed, "policy": policy or params.policy,
            **{k: summary.get(k) for k in COLUMNS[3:]}} | target_steps(summary)


def target_steps(summary: dict) -> dict:
    """A target search's stage-2 steps until all targets were found and until all knew,
    from its summary (empty columns for other runs or targets not found)."""
    k0, targets = summary.get("consensus_steps"), summary.get("targets")
    if k0 is None or not targets:
        return {}
    found = [t["found_step"] for t in targets]
    known = summary.get("targets_known_step")
    return {"targets_found_steps": max(found) - k0 if None not in found else None,
            "targets_known_steps": known - k0 if known is not None else None}


def run_shipped(task: tuple[RunParams, str | None], engine: str) -> dict:
    """one_run on a cluster worker, which may not see this machine's files: the map travels
    as its YAML text and is written to a temporary file there."""
    params, map_text = task
    if map_text is None:
        return one_run(params, engine)
    with tempfile.TemporaryDirectory(prefix="trigrid-map-") as tmp:
        path = Path(tmp) / Path(params.map).name
        path.write_text(map_text)
        return one_run(replace(params, map=str(path)), engine)


def key(row: dict) -> Key:
    return (str(row["policy"]), int(row["robots"]), int(row["seed"]))


def progress_bar(done: int, total: int, started: float, skipped: int) -> str:
    width = 30
    frac = done / total if total else 1.0
    fill = int(width * frac)
    el = time.monotonic() - started
    ran = done - skipped
    eta = el / ran * (total - done) if ran else 0.0
    return (f"\r[{'#' * fill}{'.' * (width - fill)}] {done}/{total} runs "
            f"{el:5.0f} s elapsed, eta {eta:5.0f} s")


def with_progress(rows: Iterator[dict], total: int, skipped: int, quiet: bool,
                  every: float = 5.0) -> Iterator[dict]:
    """The rows as they come, with the progress bar on stderr (redrawn on a terminal, a line
    every `every` s in a log)."""
    started, shown, finished = time.monotonic(), 0.0, skipped
    tty = sys.stderr.isatty()
    for row in rows:
        finished += 1
        yield row
        now = time.monotonic()
        if not quiet and (tty or now - shown > every or finished == total):
            shown = now
            line = progress_bar(finished, total, started, skipped)
            sys.stderr.write(line if tty else line.lstrip("\r") + "\n")
            sys.stderr.flush()
    if not quiet and tty:
        sys.stderr.write("\n")


def run_pool(fn: Callable[[Any], dict], args: list, jobs: int, total: int, skipped: int,
             quiet: bool, every: float = 5.0) -> Iterator[dict]:
    """fn(arg) for every arg on a process pool, yielding each row as it finishes, with the
    progress bar.

    At most two tasks per worker are queued, so an interrupted run loses little and the
    caller can write each row (a resumable CSV) as it comes.
    """
    def rows() -> Iterator[dict]:
        with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
            pending: set[Future] = set()
            queue = list(args)
            while queue or pending:
                while queue and len(pending) < 2 * max(1, jobs):
                    pending.add(pool.submit(fn, queue.pop(0)))
                fin, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in fin:
                    yield f.result()

    return with_progress(rows(), total, skipped, quiet, every)


def connect(address: str, timeout: float = 15.0) -> Any:
    """A client of the Dask distributed scheduler at `address`, with at least one worker."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - distributed is in requirements.txt
        raise SweepError("--cluster needs the distributed package: pip install distributed"
                         ) from None
    try:
        client = Client(address, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        client.wait_for_workers(1, timeout=2 * timeout)
    except TimeoutError:
        client.close()
        raise SweepError(f"the Dask scheduler at {address} has no workers: start some with "
                         f"`dask worker {address}` where trigrid is installed") from None
    return client


def run_cluster(fn: Callable[[Any], dict], args: list, client: Any, total: int,
                skipped: int, quiet: bool, every: float = 5.0) -> Iterator[dict]:
    """run_pool's rows, computed by the workers of a Dask distributed cluster (`dask
    scheduler` and `dask worker`, here or on other machines) instead of local processes."""
    from distributed import as_completed

    rows = (fut.result() for fut in as_completed(client.map(fn, args, pure=False)))
    return with_progress(rows, total, skipped, quiet, every)


def read_rows(csv_path: Path, columns: list[str] = COLUMNS) -> list[dict]:
    """The rows a resumable CSV already holds; one with other columns (an older trigrid's)
    is refused, since its rows cannot be resumed."""
    if not csv_path.exists() or csv_path.stat().st_size == 0:
        return []
    with csv_path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames != columns:
            raise SweepError(f"{csv_path} has the columns {','.join(reader.fieldnames or [])}, "
                             f"not {','.join(columns)} (an older trigrid wrote it): choose "
                             "another --out, or remove that directory to run it again")
        return list(reader)


def sweep(base: RunParams, robot_counts: list[int], trials: int, out: Path, engine: str,
          jobs: int, first_seed: int = 0, quiet: bool = False,
          policies: list[str] | None = None, cluster: str | None = None) -> list[dict]:
    """Run every (policy, robots, seed) not yet in out/sweep.csv; return the asked-for rows.

    With `cluster` (a Dask scheduler address) the runs go to that cluster's workers."""
    policies = policies or [base.policy]
    if not robot_counts or min(robot_counts) < 1:
        raise SweepError("--robots needs a list of positive counts, e.g. 1,2,3,4")
    if trials < 1:
        raise SweepError("--trials must be at least 1")
    csv_path = out / "sweep.csv"
    rows = read_rows(csv_path)
    # the policy is part of each row's key, not of the sweep: policies can be added later
    meta = {"map": base.map, "engine": engine,
            "params": json.loads(replace(base, robots=0, seed=0, policy="paper").to_json())}
    meta_path = out / "sweep.json"
    if meta_path.exists() and json.loads(meta_path.read_text()) != meta:
        raise SweepError(f"{out} holds a sweep with other parameters (see {meta_path}): "
                         "choose another --out")
    client = connect(cluster) if cluster else None   # before anything is written
    out.mkdir(parents=True, exist_ok=True)
    meta_path.write_text(json.dumps(meta, indent=2))
    done = {key(r) for r in rows}
    seeds = range(first_seed, first_seed + trials)
    tasks = [(p, n, s) for n in robot_counts for p in policies for s in seeds]
    todo = [t for t in tasks if t not in done]
    new_file = not csv_path.exists() or csv_path.stat().st_size == 0
    runs = [replace(base, policy=p, robots=n, seed=s) for p, n, s in todo]
    if client is not None:
        map_text = Path(base.map).read_text() if Path(base.map).is_file() else None
        rows_in = run_cluster(partial(run_shipped, engine=engine), [(r, map_text) for r in runs],
                              client, len(tasks), len(tasks) - len(todo), quiet)
    else:
        rows_in = run_pool(partial(one_run, engine=engine), runs, jobs, len(tasks),
                           len(tasks) - len(todo), quiet)
    try:
        with csv_path.open("a", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=COLUMNS)
            if new_file:
                writer.writeheader()
            for row in rows_in:
                writer.writerow(row)
                fh.flush()
                rows.append({k: "" if v is None else str(v) for k, v in row.items()})
    finally:
        if client is not None:
            client.close()
    wanted = set(tasks)
    return [r for r in rows if key(r) in wanted]


def completed(row: dict) -> bool:
    """A CSV row's `complete`, as the csv module wrote it (or a row not yet written)."""
    return row["complete"] in (True, "True", "true", "1")


def policies_of(rows: list[dict]) -> list[str]:
    """The policies in the rows, in registry order (unknown names last)."""
    from trigrid_agent.policy import POLICIES

    names = {str(r["policy"]) for r in rows}
    return [p for p in POLICIES if p in names] + sorted(names - set(POLICIES))


TABLES = {  # mode -> (what, columns as (header, CSV column))
    "search": ("search steps and lb_ratio", (("median", "search_steps"), ("q25", "search_steps"),
                                             ("q75", "search_steps"), ("lb_ratio", "lb_ratio"))),
    "patrol": ("idleness per |T^|/n, median", (("average", "idleness_average_norm"),
                                               ("worst", "idleness_worst_norm"))),
    "targets": ("stage-2 steps, median", (("all found", "targets_found_steps"),
                                          ("all known", "targets_known_steps"))),
}


def table(rows: list[dict], mode: str = "search") -> str:
    """Per policy and robot count: runs, completed, and the mode's figures (search steps with
    quartiles and lb_ratio; idleness; steps to find the targets)."""
    import numpy as np

    what, columns = TABLES[mode]
    lines: list[str] = []
    for policy in policies_of(rows):
        if lines:
            lines.append("")
        lines += [f"policy {policy}: {what}",
                  "robots  runs  complete" + "".join(f"{h:>10s}" for h, _ in columns)]
        mine = [r for r in rows if r["policy"] == policy]
        for n in sorted({int(r["robots"]) for r in mine}):
            sel = [r for r in mine if int(r["robots"]) == n]
            ok = [r for r in sel if completed(r)]
            cells = []
            for header, column in columns:
                among = ok if column in ("search_steps", "lb_ratio") else sel
                values = [float(r[column]) for r in among if r.get(column) not in (None, "")]
                pct = {"q25": 25, "q75": 75}.get(header, 50)
                v = float(np.percentile(values, pct)) if values else float("nan")
                cells.append(f"{v:10.2f}" if column.startswith(("lb_", "idleness"))
                             else f"{v:10.0f}")
            lines.append(f"{n:6d}  {len(sel):4d}  {len(ok):8d}" + "".join(cells))
    return "\n".join(lines)


def default_jobs() -> int:
    return max(1, min(len(os.sched_getaffinity(0)), 8))

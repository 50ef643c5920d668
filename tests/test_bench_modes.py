"""bench/modes.py on a small scale: its tables are the medians of its own raw rows."""

from __future__ import annotations

import csv
import statistics
import subprocess
import sys

from conftest import ROOT


def test_modes_bench_tables_are_the_medians_of_its_rows(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "modes.py"), "--out", str(tmp_path),
                        "--maps", "corridors", "--robots", "3", "--seeds", "2",
                        "--target-robots", "3", "--targets", "2", "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    md = (tmp_path / "modes.md").read_text()
    with (tmp_path / "patrol.csv").open() as fh:
        patrol = list(csv.DictReader(fh))
    assert len(patrol) == 4 * 2 and {p["policy"] for p in patrol} == {
        "random", "conscientious", "cycle", "unlimited-radio"}
    # the yardstick is cycle from the same starts with every robot heard: its own run
    from trigrid_world import engine
    from trigrid_world.params import RunParams
    for seed in (0, 1):
        params = RunParams(map="corridors", robots=3, seed=seed, policy="cycle", mode="patrol")
        s = engine.drive(*engine.build(params, unlimited_radio=True)).summary()
        row = next(p for p in patrol if p["policy"] == "unlimited-radio" and p["seed"] == str(seed))
        assert float(row["idleness_worst_norm"]) == s["idleness_worst_norm"]
    for policy in ("random", "conscientious", "cycle", "unlimited-radio"):
        avg = [float(p["idleness_average_norm"]) for p in patrol if p["policy"] == policy]
        assert f"| corridors | {policy} | 2 | {statistics.median(avg):.2f} " in md
    with (tmp_path / "targets.csv").open() as fh:
        targets = list(csv.DictReader(fh))
    assert len(targets) == 2 * 2 * 2     # policies x seeds x (target search, plain search)
    hunt = [float(t["targets_found_steps"]) for t in targets
            if t["policy"] == "split" and t["targets"] == "2"]
    full = [float(t["search_steps"]) for t in targets
            if t["policy"] == "split" and t["targets"] == "0"]
    f, s = statistics.median(hunt), statistics.median(full)
    assert f"| corridors | split | 3 | {f:.0f} |" in md and f"| {s:.0f} | {f / s:.2f} |" in md

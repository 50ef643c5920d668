"""bench/policies.py on a tiny grid: it writes its tables and picture, resumes, and its
medians count incomplete runs as infinitely long."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from dataclasses import replace

import pytest

from conftest import ROOT, bench_module
from trigrid_tools import central
from trigrid_tools.omniscient import cover_steps, edge_masks
from trigrid_world import engine
from trigrid_world.mapfile import parse
from trigrid_world.params import RunParams


@pytest.fixture(scope="module")
def bench():
    return bench_module("policies")


def read(path):
    with path.open() as fh:
        return list(csv.DictReader(fh))


def run_bench(argv: list[str]) -> str:
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "policies.py"), *argv],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_a_small_bench_writes_its_tables_and_resumes(bench, tmp_path):
    argv = ["--out", str(tmp_path), "--robots", "3", "--seeds", "2", "--maps",
            "corridors,random-1", "--policies", "nearest", "--jobs", "2", "--quiet"]
    out = run_bench(argv)
    raw = read(tmp_path / "runs.csv")
    # paper is the yardstick: run even though only nearest was asked for; central,
    # omniscient and unlimited-radio always
    assert sorted((r["map"], r["policy"], r["seed"]) for r in raw) == sorted(
        (m, p, s) for m in ("corridors", "random-1")
        for p in ("paper", "nearest", "central", "omniscient", "unlimited-radio")
        for s in ("0", "1"))
    text = (tmp_path / "maps" / "random-1.yaml").read_text()
    assert text == bench.random_map_yaml("random-1") and parse(text, "random-1")
    for r in raw:
        spec = "corridors" if r["map"] == "corridors" else str(tmp_path / "maps" / "random-1.yaml")
        params = RunParams(map=spec, robots=3, seed=int(r["seed"]), policy="paper")
        if r["policy"] in ("central", "omniscient"):
            world, _ = engine.through_stage1(params)
            masks = edge_masks(world.wmap, world.reference, world.vertices)
            if r["policy"] == "omniscient":
                plan = cover_steps(masks, world.search_starts)
            else:
                plan = central.search_steps(masks, world.search_starts, central.sensed_sets(
                    world.reference, world.vertices, world.sensing_reach))
            assert int(r["search_steps"]) == plan and r["end_reason"] == "reference"
            assert int(r["lower_bound"]) == world.lower_bound <= plan
            continue
        if r["policy"] == "unlimited-radio":
            # split from the same starts, every robot within rc of every other from step 0
            world, robots = engine.build(replace(params, policy="split"), unlimited_radio=True)
            assert world.positions == engine.build(params)[0].positions
            first = engine.step(world, robots)
            assert all(len(o.neighbours) == 2 for o in first.observations.values())
            s = engine.drive(world, robots).summary()
            assert int(r["search_steps"]) == s["search_steps"] and s["complete"]
            continue
        s = engine.run(replace(params, policy=r["policy"])).summary()
        assert int(r["search_steps"]) == s["search_steps"] and float(r["lb_ratio"]) == s["lb_ratio"]
    table = read(tmp_path / "policies.csv")
    assert [(c["map"], c["policy"]) for c in table] == [
        (m, p) for m in ("corridors", "random-1")
        for p in ("nearest", "central", "omniscient", "unlimited-radio")]
    for c in table[::4]:
        mine = [r for r in raw if r["map"] == c["map"]]
        steps = {p: sorted(int(r["search_steps"]) for r in mine if r["policy"] == p)
                 for p in ("paper", "nearest")}
        median = {p: sum(v) / 2 for p, v in steps.items()}
        assert float(c["median_search_steps"]) == median["nearest"]
        assert float(c["steps_vs_paper"]) == pytest.approx(median["nearest"] / median["paper"])
    md = (tmp_path / "policies.md").read_text()
    assert "| corridors | 3 |" in md and "nearest ÷ paper" in md
    assert (tmp_path / "policies.png").stat().st_size > 10_000
    assert "omniscient lb_ratio" in md and "| omniscient |" in md
    assert "central lb_ratio" in md and "| central |" in md
    assert "unlimited-radio lb_ratio" in md and "| unlimited-radio |" in md
    assert "20 runs, 20 of them now" in out and md in out
    again = run_bench(argv)
    assert read(tmp_path / "runs.csv") == raw
    assert "20 runs, 0 of them now" in again


def test_incomplete_runs_count_as_infinitely_long(bench):
    def row(policy, seed, steps):
        return {"map": "m", "policy": policy, "robots": "2", "seed": str(seed),
                "search_steps": "" if steps is None else str(steps),
                "complete": str(steps is not None), "lb_ratio": "" if steps is None else "2.0",
                "end_reason": "complete" if steps else "max_steps (9) reached"}

    rows = [row("paper", 0, 10), row("paper", 1, None), row("paper", 2, None),
            row("nearest", 0, 4), row("nearest", 1, 6), row("nearest", 2, None)]
    cells = {c["policy"]: c for c in bench.cells(rows, ["m"], [2], ["paper", "nearest"])}
    assert math.isinf(cells["paper"]["median_search_steps"])
    assert cells["nearest"]["median_search_steps"] == 6 and cells["nearest"]["complete"] == 2
    assert math.isnan(cells["nearest"]["steps_vs_paper"])
    assert bench.fmt(cells["paper"]["median_search_steps"]) == "inc."

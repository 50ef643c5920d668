"""Patrol mode (issue 10, part 1): eq. (4) without the stop rule, for a window after T^ was
first covered, and the idleness metrics recomputed here from the run's own positions."""

from __future__ import annotations

import json
import math
import subprocess

import pytest

from conftest import TRIGRID
from trigrid_agent.messages import SEARCH
from trigrid_world import engine
from trigrid_world.params import RunParams


def recompute(params: RunParams) -> tuple[dict, dict]:
    """(summary, idleness from the positions of every step, by this test's own reckoning)."""
    last: dict = {}
    per_step: list[tuple[float, int]] = []
    covered_at: list[int] = []

    pending: list[tuple[int, tuple[float, float]]] = []

    def on_step(world, _exchange) -> None:
        # a robot in stage 2 visits where it stands; visits before the team agreed count
        # once the common grid is known
        pending.extend((world.k, world.positions[i]) for i in sorted(world.live)
                       if world.stages[i] == SEARCH)
        ref = world.reference
        if ref is None:
            return
        for k, p in pending:
            lb = ref.label(p)
            if lb in world.vertices and math.dist(ref.vertex(lb), p) <= 1e-2 * world.wmap.side:
                last[lb] = k
        pending.clear()
        if covered_at:
            idle = [world.k - last[v] for v in world.vertices]
            per_step.append((sum(idle) / len(idle), max(idle)))
        elif len(last) == len(world.vertices):
            covered_at.append(world.k)

    world = engine.run(params, on_step)
    s = world.summary()
    n = len(world.vertices) / params.robots
    avg = sum(a for a, _ in per_step) / len(per_step)
    worst = max(w for _, w in per_step)
    return s, {"idleness_average": avg, "idleness_worst": worst,
               "idleness_average_norm": avg / n, "idleness_worst_norm": worst / n,
               "patrol_steps": len(per_step), "covered_at": covered_at[0]}


@pytest.mark.parametrize("policy", ["paper", "split"])
def test_patrol_runs_the_window_and_its_idleness_is_what_the_positions_say(policy):
    params = RunParams(map="corridors", robots=5, seed=2, policy=policy, mode="patrol",
                       patrol_steps=150)
    s, mine = recompute(params)
    assert s["complete"] and s["mode"] == "patrol"
    assert s["steps"] == mine["covered_at"] + 150 == s["consensus_steps"] + s["search_steps"] + 150
    assert s["patrol_steps"] == mine["patrol_steps"] == 150
    for key in ("idleness_average", "idleness_average_norm", "idleness_worst_norm"):
        assert s[key] == pytest.approx(mine[key], rel=1e-5), key
    assert s["idleness_worst"] == mine["idleness_worst"]
    assert "patrol window of 150 steps" in s["end_reason"]


def test_the_default_window_is_20_times_the_vertices_per_robot():
    s = engine.run(RunParams(map="corridors", robots=6, seed=1, mode="patrol")).summary()
    assert s["patrol_steps"] == 20 * math.ceil(s["vertices"] / 6)


def test_search_mode_is_unchanged_and_has_no_idleness():
    s = engine.run(RunParams(map="corridors", robots=3, seed=0)).summary()
    assert s["mode"] == "search" and "idleness_average" not in s
    assert s["end_reason"] == "complete"


def test_a_ros_patrol_run_gives_the_direct_run(tmp_path):
    args = ["--map", "corridors", "--robots", "3", "--seed", "4", "--mode", "patrol",
            "--patrol-steps", "40", "--quiet", "--no-plot"]
    out = {}
    for name, extra in (("direct", ["--engine", "direct"]), ("ros", ["--in-process"])):
        r = subprocess.run([str(TRIGRID), "run", *args, *extra, "--out", str(tmp_path / name)],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        out[name] = json.loads((tmp_path / name / "summary.json").read_text())
    keys = ("steps", "search_steps", "idleness_average", "idleness_worst", "path_lengths")
    assert {k: out["ros"][k] for k in keys} == {k: out["direct"][k] for k in keys}


@pytest.mark.parametrize("args", [["--patrol-steps", "0"], ["--patrol-steps", "-5"],
                                  ["--mode", "bogus"]])
def test_bad_patrol_input_is_one_line_exit_2(tmp_path, args):
    out = tmp_path / "o"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--mode", "patrol", *args,
                        "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "trigrid:" in r.stderr
    assert not out.exists()

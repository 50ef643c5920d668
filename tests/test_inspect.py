"""Bag inspection and pictures, read back from real recordings."""

import json
import subprocess

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from conftest import TRIGRID
from trigrid_agent.policy import SEARCH_POLICIES as POLICIES
from trigrid_tools.bagfile import BagError, read
from trigrid_tools.inspect import bound, inspect, report
from trigrid_tools.plots import coverage_compare_axes


@pytest.fixture(scope="module")
def direct_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "r"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--map", "corridors",
                        "--robots", "4", "--seed", "7", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (out / "trajectories.png").stat().st_size > 10_000
    return out


def test_inspect_agrees_with_the_summary(direct_run):
    summary = json.loads((direct_run / "summary.json").read_text())
    rep = report(read(direct_run / "bag"))
    for key in ("consensus_steps", "search_steps", "complete", "vertices", "seed", "map"):
        assert rep[key] == summary[key], key
    assert [s["first_visits"] for s in rep["robot_stats"]] == summary["first_visits"]
    assert [s["path_length"] for s in rep["robot_stats"]] == pytest.approx(summary["path_lengths"])
    assert rep["coverage_reached_at"]["100%"] == summary["steps"]
    assert rep["messages"]["/robot_4/state"] == summary["steps"]
    assert rep["radio_bytes"]["outbox"] > 0
    assert not rep["truncated"]


def test_inspect_recomputes_the_lower_bound_and_the_radio_budget(direct_run):
    summary = json.loads((direct_run / "summary.json").read_text())
    run = read(direct_run / "bag")
    run.summary = None  # nothing may come from the run's own account of itself
    rep = report(run)
    for key in ("lower_bound", "farthest_vertex", "lb_ratio", "radio_bytes_per_robot_step"):
        assert rep[key] == summary[key], key
    assert rep["lower_bound"] > 0 and rep["lb_ratio"] > 1
    assert rep["radio_bytes"]["outbox"] == summary["radio_bytes"]
    assert rep["radio_bytes"]["map_share"] == summary["radio_map_share"]
    assert 0 < rep["radio_bytes"]["map_share"] < 1
    text = inspect(direct_run / "bag")
    assert f"lower bound: {summary['lower_bound']} steps" in text
    assert f"search / bound = {summary['lb_ratio']:.2f}" in text
    assert f"{summary['radio_bytes_per_robot_step']:.1f} bytes per robot per step" in text


def test_the_bound_is_the_worlds_bound_on_several_runs(tmp_path):
    from trigrid_tools.cli import main

    for i, (map_name, n, seed) in enumerate([("paper_like", 5, 3), ("office", 2, 1),
                                             ("corridors", 9, 0)]):
        out = tmp_path / str(i)
        assert main(["run", "--engine", "direct", "--map", map_name, "--robots", str(n),
                     "--seed", str(seed), "--out", str(out), "--quiet", "--no-plot",
                     "--max-steps", "300"]) in (0, 1)
        summary = json.loads((out / "summary.json").read_text())
        assert summary["lower_bound"] is not None
        got = bound(read(out / "bag"))
        assert got == {k: summary[k] for k in ("lower_bound", "farthest_vertex",
                                               "visited_at_agreement")}, map_name


def test_inspect_cli_text_json_and_pictures(direct_run, tmp_path):
    r = subprocess.run([str(TRIGRID), "inspect", str(direct_run / "bag"), "--json",
                        "--plot", str(tmp_path / "pics")], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["robots"] == 4 and data["complete"]
    for name in ("fig2_positions.png", "fig3_trajectories.png", "coverage.png",
                 "consensus.png"):
        assert (tmp_path / "pics" / name).stat().st_size > 10_000, name
    assert sorted(p.name for p in (tmp_path / "pics").iterdir()) == [
        "consensus.png", "coverage.png", "fig2_positions.png", "fig3_trajectories.png"]
    text = inspect(direct_run / "bag" / "trigrid_0.mcap")
    assert "stage 1: one grid after" in text and "/robot_1/radio/outbox" in text


@pytest.fixture(scope="module")
def policy_runs(tmp_path_factory):
    """The same start (corridors, 4 robots, seed 7) searched with every policy."""
    base = tmp_path_factory.mktemp("policies")
    outs = []
    for p in POLICIES:
        out = base / p
        r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--map", "corridors",
                            "--robots", "4", "--seed", "7", "--policy", p, "--out", str(out),
                            "--quiet", "--no-plot"], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        outs.append(out)
    return outs


def test_inspect_several_bags_compares_them(policy_runs, tmp_path):
    bags = [str(o / "bag") for o in policy_runs]
    r = subprocess.run([str(TRIGRID), "inspect", *bags, "--plot", str(tmp_path / "pics")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert [p.name for p in (tmp_path / "pics").iterdir()] == ["coverage_compare.png"]
    assert (tmp_path / "pics" / "coverage_compare.png").stat().st_size > 10_000
    table = r.stdout[r.stdout.index("policy     robots"):].splitlines()
    for line, out, p in zip(table[1:], policy_runs, POLICIES, strict=False):
        summary = json.loads((out / "summary.json").read_text())
        assert line.split()[:6] == [p, "4", "7", str(summary["search_steps"]),
                                    str(summary["lower_bound"]), f"{summary['lb_ratio']:.2f}"]
    r = subprocess.run([str(TRIGRID), "inspect", *bags, "--json"], capture_output=True,
                       text=True, timeout=300)
    data = json.loads(r.stdout)
    assert [x["policy"] for x in data["runs"]] == list(POLICIES)


def test_coverage_compare_has_one_line_per_bag_from_stage_2_step_0(policy_runs):
    runs = [read(o / "bag") for o in policy_runs]
    fig, ax = plt.subplots()
    coverage_compare_axes(ax, runs)
    lines = ax.get_lines()
    assert [ln.get_label() for ln in lines] == [f"{p}, 4 robots" for p in POLICIES]
    for ln, out in zip(lines, policy_runs, strict=True):
        summary = json.loads((out / "summary.json").read_text())
        x, y = list(ln.get_xdata()), list(ln.get_ydata())
        assert x[0] == 0 and x[-1] == summary["search_steps"] and y[-1] == 100.0
        assert y[-2] < 100.0
    plt.close(fig)


def test_a_truncated_bag_is_still_read(direct_run, tmp_path):
    data = (direct_run / "bag" / "trigrid_0.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    run = read(cut)
    assert run.truncated and run.steps and run.info["robots"] == 4
    assert "TRUNCATED" in inspect(cut)


@pytest.mark.parametrize("make", ["missing", "text", "empty_dir"])
def test_not_a_bag_is_a_one_line_error(tmp_path, make):
    p = tmp_path / "thing"
    if make == "text":
        p = tmp_path / "x.mcap"
        p.write_text("hello")
    elif make == "empty_dir":
        p.mkdir()
    with pytest.raises(BagError):
        read(p)
    r = subprocess.run([str(TRIGRID), "inspect", str(p)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("params,lost,back", [
    (dict(map="apartment", robots=2, seed=25, policy="split", comm_delay=3), 40, 90),
    (dict(map="corridors", robots=2, seed=392, policy="cycle", message_loss=0.3, comm_delay=3,
          mode="patrol", patrol_steps=200), 40, 90),
    (dict(map="corridors", robots=3, seed=2, policy="cycle", comm_delay=3, mode="patrol",
          patrol_steps=400), 30, 300),
], ids=["search", "patrol", "patrol-covered-before"])
def test_a_team_that_took_another_lattice_completes_and_inspect_follows(tmp_path, params, lost,
                                                                        back):
    """Robot 1, lost before the team had one origin, comes back on a lattice of its own (it
    froze its grid alone), and the team takes it (lowest origin). T^ follows the team there,
    the run completes, and the bag's replay of the world's rule gives the summary's figures,
    the lower bound and the idleness too (in the last case T^ had been covered on the old
    lattice: the patrol's window starts again on the new one)."""
    from trigrid_world import engine
    from trigrid_world.params import RunParams
    from trigrid_world.run_record import DirectRecorder

    p = RunParams(**params)
    world, robots = engine.build(p)
    rec = DirectRecorder(tmp_path / "bag", world, p)
    while not world.done:
        ex = engine.step(world, robots)
        rec.step(world, ex.observations, ex.inboxes, ex.replies)
        if world.k == lost:
            world.mark_lost(1)
        if world.k == back:
            world.rejoin(1)
    s = world.summary()
    rec.close(s)
    assert s["complete"] and s["end_reason"] != f"max_steps ({p.max_steps}) reached"
    again = [e for es in world.events.values() for e in es if "another lattice" in e]
    assert len(again) == 1 and f"{s['vertices']} vertices" in again[0]
    assert s["consensus_steps"] > back and s["search_steps"] >= s["lower_bound"]
    run = read(tmp_path / "bag")
    run.summary = None
    rep = report(run)
    for key in ("consensus_steps", "search_steps", "lower_bound", "farthest_vertex", "lb_ratio",
                "visited_at_agreement", "vertices", "complete"):
        assert rep[key] == s[key], key
    if p.mode == "patrol":
        idle = run.idleness(run.world_map())
        assert idle is not None and len(idle.steps) == s["patrol_steps"] == p.patrol_steps
        assert sum(idle.average) / len(idle.average) == pytest.approx(s["idleness_average"])
        assert max(idle.worst) == s["idleness_worst"]

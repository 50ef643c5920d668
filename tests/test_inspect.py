"""Bag inspection and pictures, read back from real recordings."""

import json
import subprocess

import pytest

from conftest import TRIGRID
from trigrid_world.bagfile import BagError, read
from trigrid_world.inspect import inspect, report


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
    assert rep["messages"]["/robot_4/move"] == summary["steps"]
    assert rep["radio_bytes"]["outbox"] >= rep["radio_bytes"]["inbox"] > 0
    assert not rep["truncated"]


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
    text = inspect(direct_run / "bag" / "trigrid_0.mcap")
    assert "stage 1: one grid after" in text and "/robot_1/radio/outbox" in text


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

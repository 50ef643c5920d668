"""bench/perf.py on a small scale: its maps hold what they promise, and what it writes is what
it measured (the direct engine's figures match a run made here)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from conftest import ROOT, bench_module
from trigrid_world import engine
from trigrid_world.mapfile import load
from trigrid_world.params import RunParams


@pytest.fixture(scope="module")
def perf():
    return bench_module("perf")


def test_sized_maps_hold_about_the_asked_vertices(perf, tmp_path):
    """Any map scales: trigrid polygons (office) and a nav2 map_server image (apartment: twelve
    robots, since its narrow doorways can keep T^ to the rooms two robots start in)."""
    for source in ("office", "apartment"):
        for want in (650, 2000):
            path = perf.sized_map(load(source), want, tmp_path)
            got = engine.run(RunParams(map=str(path), robots=12, seed=0, max_steps=80)).summary()
            assert abs(got["vertices"] - want) / want < 0.05, (source, got["vertices"])


def test_a_scaled_map_is_w_scaled_with_the_maps_grid_and_ranges(perf, tmp_path):
    """bench/policy_speed.py's office at 1.8 is the office's W times 1.8, nothing else."""
    from shapely import affinity

    office = load("office")
    scaled = load(str(perf.scaled_map(office, 1.8, tmp_path)))
    assert scaled.free.equals(affinity.scale(office.free, 1.8, 1.8, origin=(0.0, 0.0)))
    assert (scaled.side, scaled.sensing_range, scaled.comm_range) == (
        office.side, office.sensing_range, office.comm_range)
    assert scaled.start is None and scaled.targets == ()


def test_perf_refuses_an_unknown_map_and_writes_nothing(tmp_path):
    out = tmp_path / "perf"
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "perf.py"), "--out", str(out),
                        "--map", str(tmp_path / "no_such_map.yaml"), "--ros", ""],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "not found" in r.stderr.splitlines()[-1]
    assert not out.exists()


def test_perf_writes_the_table_csv_json_and_pictures(perf, tmp_path):
    out = tmp_path / "perf"
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "perf.py"), "--out", str(out),
                        "--robots", "1,3", "--sizes", "650", "--ros", "", "--repeats", "2",
                        "--steps", "30"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "perf.csv").open()))
    assert [(x["part"], x["robots"], x["seed"]) for x in rows] == [
        ("direct", "1", "0"), ("direct", "1", "1"), ("direct", "3", "0"), ("direct", "3", "1"),
        ("direct_map", "12", "0"), ("direct_map", "12", "1")]
    for x in rows:
        assert int(x["steps"]) == 30 and float(x["ms_per_step"]) > 0
        robots_per_step = int(x["robots"])
        rate = float(x["robot_steps_per_s"])
        assert rate == pytest.approx(robots_per_step * 1000 / float(x["ms_per_step"]), rel=1e-6)
    # the radio bytes are the direct engine's own figure for that run
    d3 = next(x for x in rows if x["part"] == "direct" and x["robots"] == "3"
              and x["seed"] == "1")
    path = perf.sized_map(load("office"), 2000, tmp_path)
    s = engine.run(RunParams(map=str(path), robots=3, seed=1, max_steps=30)).summary()
    assert float(d3["radio_bytes_per_robot_step"]) == s["radio_bytes_per_robot_step"]
    assert int(d3["vertices"]) == s["vertices"]
    medians = json.loads((out / "perf.json").read_text())["medians"]
    assert set(medians) == {"direct/1", "direct/3", "direct_map/650"}
    assert medians["direct_map/650"]["robots"] == 12
    assert (out / "perf_robots.png").stat().st_size > 5000
    assert (out / "perf_map.png").stat().st_size > 5000
    assert "direct" in r.stdout and "robot-steps/s" in r.stdout


def test_perf_ros_rows_host_k_robots_a_process(tmp_path):
    """--robots-per-process K reaches trigrid run: 3 robots, 2 a process, are 2 agent
    processes (a team above 119 robot processes needs it)."""
    out = tmp_path / "perf"
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "perf.py"), "--out", str(out),
                        "--robots", "1", "--sizes", "650", "--steps", "5", "--repeats", "1",
                        "--ros", "3", "--ros-steps", "8", "--robots-per-process", "2",
                        "--map", "corridors"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    rows = {x["part"]: x for x in csv.DictReader((out / "perf.csv").open())}
    assert (rows["ros_processes"]["robots_per_process"],
            rows["ros_processes"]["agent_processes"]) == ("2", "2")
    assert rows["ros_in_process"]["agent_processes"] == ""
    assert int(rows["ros_processes"]["steps"]) == 7 and float(rows["ros_processes"]["rss_mib"]) > 20

"""bench/startup.py on a small scale: it starts the runs, reads the time to the first step
from the world's log, and counts a run whose robots never came up as a failure."""

from __future__ import annotations

import csv
import subprocess
import sys

from conftest import ROOT, bench_module


def test_the_startup_bench_times_the_first_step(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "startup.py"), "--robots", "3",
                        "--runs", "2", "--map", "corridors", "--max-steps", "3", "--out",
                        str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "3 robot processes on corridors: 2/2 came up" in r.stdout
    with (tmp_path / "startup.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [row["ok"] for row in rows] == ["True", "True"]
    assert all(0 < float(row["ready_s"]) <= float(row["first_step_s"]) < float(row["wall_s"])
               for row in rows)


def test_a_world_log_without_the_clock_is_a_failure(tmp_path, monkeypatch):
    bench = bench_module("startup")
    out = tmp_path / "run"

    def fake_run(cmd, **kw):
        (out / "logs").mkdir(parents=True)
        (out / "logs" / "world.log").write_text(
            "[ERROR] [world]: robots [2, 3] did not come up within 120 s\n")
        for i in (1, 2, 3):
            (out / "logs" / f"robot_{i}.log").write_text("" if i == 3 else "up\n")
        return subprocess.CompletedProcess(cmd, 1, "", "trigrid: robots [2, 3] did not come up")

    monkeypatch.setattr(bench.subprocess, "run", fake_run)
    row = bench.one(3, "corridors", 0, 3, out)
    assert not row["ok"] and row["missing"] == "2 3" and row["missing_with_empty_log"] == "3"


def test_robots_sharing_a_process_have_their_log_found(tmp_path):
    """With --robots-per-process a robot's lines are in robots_<a>-<b>.log: a missing robot
    whose shared log is empty is told apart from one whose log has lines."""
    bench = bench_module("startup")
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "robots_1-4.log").write_text("robot 1 up\n")
    (logs / "robots_5-6.log").write_text("")
    assert bench.robot_log(logs, 3) == logs / "robots_1-4.log"
    assert bench.robot_log(logs, 6) == logs / "robots_5-6.log"
    assert bench.robot_log(logs, 7) == logs / "robot_7.log"
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "startup.py"), "--robots", "4",
                        "--runs", "1", "--map", "corridors", "--max-steps", "3",
                        "--robots-per-process", "2", "--out", str(tmp_path / "b")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "4 robots, 2 a process on corridors: 1/1 came up" in r.stdout


def test_the_startup_bench_passes_its_hosting_options_on(tmp_path, monkeypatch):
    """--parameter-services and --robots-per-process reach every `trigrid run`; auto, the
    default, is left to the run."""
    bench = bench_module("startup")
    commands: list[list[str]] = []

    def fake_run(cmd, **kw):
        commands.append(cmd)
        return subprocess.CompletedProcess(cmd, 1, "", "trigrid: no world")

    monkeypatch.setattr(bench.subprocess, "run", fake_run)
    base = ["--robots", "4", "--runs", "2", "--map", "corridors", "--out", str(tmp_path)]
    assert bench.main([*base, "--parameter-services", "off", "--robots-per-process", "2"]) == 1
    assert len(commands) == 2
    for cmd in commands:
        i = cmd.index("--parameter-services")
        assert cmd[i + 1] == "off" and cmd[cmd.index("--robots-per-process") + 1] == "2"
    commands.clear()
    bench.main(base)
    assert commands and not any("--parameter-services" in c for c in commands)

"""Faults: robots die and come back, the radio drops and delays, runs are interrupted or
their world is killed. The team finishes, or the run fails cleanly; no recording is lost."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import TRIGRID
from trigrid_tools.bagfile import read, recover
from trigrid_tools.inspect import report
from trigrid_world import engine, launcher, runners
from trigrid_world.launcher import agent_command, processes_of
from trigrid_world.mapfile import load
from trigrid_world.params import RunParams
from trigrid_world.progress import ProgressLine


def start(out: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([str(TRIGRID), "run", "--out", str(out), "--quiet", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_clock(out: Path, proc: subprocess.Popen, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    log = out / "logs" / "world.log"
    while time.monotonic() < deadline:
        if log.exists() and "starting the clock" in log.read_text(errors="replace"):
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("the run never started")


def pids_of(out: Path) -> list[int]:
    return list(processes_of(out))


def pid_of(out: Path, needle: str) -> int:
    for pid, cmd in processes_of(out).items():
        if needle in cmd:
            return pid
    raise AssertionError(f"no process {needle!r}")


@pytest.mark.parametrize("trial", range(3))
def test_a_killed_robot_is_marked_lost_and_the_rest_finish(tmp_path, trial):
    rng = np.random.default_rng(trial)
    victim = int(rng.integers(1, 5))
    out = tmp_path / "run"
    proc = start(out, "--map", "paper_like", "--robots", "4", "--seed", str(10 + trial),
                 "--step-timeout", "1.0")
    wait_for_clock(out, proc)
    time.sleep(float(rng.uniform(0.1, 0.8)))
    os.kill(pid_of(out, f"robot_id:={victim} "), signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=240)
    assert proc.returncode == 0, stdout + stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"]
    assert list(summary["lost"]) == [str(victim)]
    rep = report(read(out / "bag"))
    assert any(e["event"] == f"robot {victim} lost" for e in rep["events"])
    assert rep["robot_stats"][victim - 1]["lost"]
    assert not pids_of(out), "no process of the run may outlive it"


def test_a_restarted_robot_rejoins(tmp_path):
    out = tmp_path / "run"
    # 2 robots, seed 0, office at a grid side of 0.4 m (about 3,900 vertices): `nearest`
    # needs some 3,100 steps (about 30 s here), long enough to restart one robot and see it
    # rejoin, and it completes surely also when the restarted robot starts over with an empty
    # map (the paper policy's random walk can then outlast max_steps)
    proc = start(out, "--map", "office", "--robots", "2", "--seed", "0", "--policy", "nearest",
                 "--side", "0.4", "--sensing-range", "0.4", "--comm-range", "0.8",
                 "--step-timeout", "1.0")
    wait_for_clock(out, proc)
    time.sleep(0.3)
    world = pid_of(out, "trigrid_world.world_node")
    env = dict(kv.split("=", 1) for kv in
               Path(f"/proc/{world}/environ").read_bytes().decode().split("\0") if "=" in kv)
    os.kill(pid_of(out, "robot_id:=2 "), signal.SIGKILL)
    log = out / "logs" / "world.log"
    deadline = time.monotonic() + 30
    while "marked lost" not in log.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert "marked lost" in log.read_text(), "the world never noticed the killed robot"
    back = subprocess.Popen(agent_command(out / "params.yaml", 2), env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        stdout, stderr = proc.communicate(timeout=240)
        assert proc.returncode == 0, stdout + stderr
        assert back.wait(timeout=15) == 0, "the restarted robot ends with the run"
    finally:
        back.kill()
    run = read(out / "bag")
    events = [e["event"] for e in report(run)["events"]]
    assert events == ["robot 2 lost", "robot 2 rejoined"]
    # the recorded ground truth: robot 2 is lost in every state from its loss up to the one
    # that says it rejoined, and live from there on
    lost = [s.lost[1] for s in run.steps]
    gone = lost.index(True)
    back_at = next(k for k, s in enumerate(run.steps) if "robot 2 rejoined" in s.events)
    assert all(lost[gone:back_at]) and not any(lost[back_at:]), (gone, back_at,
                                                                lost[back_at - 2:back_at + 2])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["lost"] == {}


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupting_a_run_ends_everything_and_keeps_the_bag(tmp_path, sig, code):
    out = tmp_path / "run"
    proc = start(out, "--robots", "1", "--seed", "6")  # a long single-robot search
    wait_for_clock(out, proc)
    time.sleep(1.0)
    t0 = time.monotonic()
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=15)
    assert proc.returncode == code, stdout + stderr
    deadline = t0 + 5.0
    while pids_of(out) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not pids_of(out), "every child ends within 5 s"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and not summary["complete"]
    assert signal.Signals(sig).name in summary["end_reason"]
    run = read(out / "bag")
    assert not run.truncated and run.steps and run.summary["interrupted"]
    assert (out / "bag" / "metadata.yaml").exists()


def test_a_killed_world_leaves_a_recoverable_bag(tmp_path):
    out = tmp_path / "run"
    proc = start(out, "--robots", "1", "--seed", "6")
    wait_for_clock(out, proc)
    time.sleep(1.5)
    os.kill(pid_of(out, "trigrid_world.world_node"), signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 1
    assert "died of signal 9" in stderr and len(stderr.strip().splitlines()) == 1
    time.sleep(0.5)
    assert not pids_of(out), "the robots end when their world is gone"
    run = read(out / "bag")
    assert run.truncated and len(run.steps) > 10
    fixed, n = recover(out / "bag", tmp_path / "fixed")
    assert n >= 4 * len(run.steps)  # obs (with the inbox), outbox, state (with the move), world
    from rosbags.rosbag2 import Reader

    with Reader(fixed) as r:
        assert r.message_count == n
    again = read(fixed)
    assert not again.truncated and len(again.steps) == len(run.steps)


@pytest.mark.parametrize("seed", range(4))
def test_stage_1_and_2_complete_with_30_percent_loss(seed):
    w = engine.run(RunParams(map="paper_like", robots=6, seed=seed, message_loss=0.3))
    s = w.summary()
    assert s["complete"] and w.visited == w.vertices
    assert s["radio_delivered"] < 0.75 * s["radio_sent"]  # the loss really happened
    assert w.grid_spread() < 1e-4


@pytest.mark.parametrize("delay", [1, 3])
def test_delayed_radio_still_completes(delay):
    w = engine.run(RunParams(map="corridors", robots=5, seed=2, comm_delay=delay,
                             message_loss=0.1))
    assert w.summary()["complete"] and w.visited == w.vertices


def test_loss_is_seeded():
    a = engine.run(RunParams(robots=4, seed=3, message_loss=0.3))
    b = engine.run(RunParams(robots=4, seed=3, message_loss=0.3))
    assert a.trajectory == b.trajectory and a.summary() == b.summary()


def test_a_robot_dying_before_the_start_fails_the_run_at_once(tmp_path):
    out = tmp_path / "run"
    proc = start(out, "--robots", "12", "--seed", "1")
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            os.kill(pid_of(out, "robot_id:=5 "), signal.SIGKILL)
            break
        except AssertionError:
            time.sleep(0.02)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1, stdout + stderr
    assert "robot_5 exited" in stderr and len(stderr.strip().splitlines()) == 1
    time.sleep(0.3)
    assert not pids_of(out)


HANGING_WORLD = """
import json, sys, time
from pathlib import Path
out = Path(sys.argv[1])
print(json.dumps({"step": 0, "stage2": 0, "robots": 2, "coverage": 0.0}), flush=True)
time.sleep(1.0)
(out / "summary.json").write_text(json.dumps({"complete": True, "end_reason": "complete"}))
time.sleep(60)                                        # ... and does not exit
"""


def test_a_world_that_hangs_after_its_summary_is_stopped_and_the_run_kept(
        tmp_path, monkeypatch, capsys):
    """The world's summary is the last thing it does (its bag is closed before): a world
    stuck in its ROS shutdown after it is stopped once WORLD_EXIT_GRACE_S have passed, and
    the run returns that summary with no process left behind."""
    out = tmp_path / "run"
    script = tmp_path / "hanging_world.py"
    script.write_text(HANGING_WORLD)
    monkeypatch.setattr(launcher, "world_command",
                        lambda param_file, remaps=(): [sys.executable, str(script), str(out)])
    monkeypatch.setattr(runners, "WORLD_EXIT_GRACE_S", 2.0)
    params = RunParams(robots=2, seed=0, max_steps=5).resolved(load(None))
    t0 = time.monotonic()
    summary = runners.run_processes(params, out, ProgressLine(True), 5.0)
    assert summary == {"complete": True, "end_reason": "complete"}
    assert time.monotonic() - t0 < 30
    assert "had not exited 2 s later: stopped" in capsys.readouterr().err
    time.sleep(0.3)
    assert not pids_of(out)

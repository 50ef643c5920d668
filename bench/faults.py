"""Fault campaign: how many faulted runs still finish, or fail cleanly.

    . scripts/env.sh && python bench/faults.py [--trials 10]

- kill: a random robot process of a 4-robot multi-process run is SIGKILLed at a random
  moment; survived = the run completes with exactly that robot marked lost, no process left;
- loss: direct runs with 30 % radio loss on random seeds; survived = complete, one grid;
- signal: SIGINT or SIGTERM during a run; survived = exit 130/143 within 5 s, no process
  left, summary marked interrupted, bag readable and not truncated.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from trigrid_tools.bagfile import read
from trigrid_world import engine
from trigrid_world.launcher import processes_of
from trigrid_world.params import RunParams

TRIGRID = Path(__file__).resolve().parents[1] / "scripts" / "trigrid"


def started(out: Path, proc: subprocess.Popen) -> bool:
    log = out / "logs" / "world.log"
    for _ in range(1200):
        if log.exists() and "starting the clock" in log.read_text(errors="replace"):
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.05)
    return False


def kill_trial(rng: np.random.Generator, seed: int, policy: str) -> bool:
    victim = int(rng.integers(1, 5))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        proc = subprocess.Popen([str(TRIGRID), "run", "--robots", "4", "--seed", str(seed),
                                 "--policy", policy,
                                 "--step-timeout", "1", "--out", str(out), "--quiet",
                                 "--no-plot"], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        if not started(out, proc):
            return False
        time.sleep(float(rng.uniform(0.0, 1.0)))
        for pid, cmd in processes_of(out).items():
            if f"robot_id:={victim} " in cmd:
                os.kill(pid, signal.SIGKILL)
        proc.wait(timeout=300)
        s = json.loads((out / "summary.json").read_text())
        time.sleep(0.3)
        return (proc.returncode == 0 and s["complete"] and list(s["lost"]) == [str(victim)]
                and not processes_of(out))


def signal_trial(sig: int) -> bool:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        proc = subprocess.Popen([str(TRIGRID), "run", "--robots", "1", "--seed", "6",
                                 "--out", str(out), "--quiet", "--no-plot"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if not started(out, proc):
            return False
        time.sleep(1.0)
        t0 = time.monotonic()
        proc.send_signal(sig)
        proc.wait(timeout=15)
        while processes_of(out) and time.monotonic() - t0 < 5:
            time.sleep(0.05)
        ok = proc.returncode == 128 + sig and not processes_of(out)
        s = json.loads((out / "summary.json").read_text())
        run = read(out / "bag")
        return ok and s["interrupted"] and not run.truncated and bool(run.steps)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--policy", default="paper", help="stage-2 policy of the runs (paper)")
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    results = {}
    results["kill a robot"] = [kill_trial(rng, 100 + t, args.policy)
                               for t in range(args.trials)]
    results["30% radio loss"] = [
        (lambda w: w.summary()["complete"] and w.grid_spread() < 1e-4)(
            engine.run(RunParams(robots=int(rng.integers(2, 13)), seed=t, message_loss=0.3,
                                 policy=args.policy)))
        for t in range(2 * args.trials)]
    results["SIGINT/SIGTERM"] = [signal_trial(s) for s in
                                 [signal.SIGINT, signal.SIGTERM] * max(1, args.trials // 4)]
    total = 0
    for name, oks in results.items():
        print(f"{name:16s} survived {sum(oks)}/{len(oks)}")
        total += len(oks) - sum(oks)
    return 1 if total else 0


if __name__ == "__main__":
    raise SystemExit(main())

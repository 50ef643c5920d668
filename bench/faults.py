"""Fault campaign: how many faulted runs still finish, or fail cleanly.

    . scripts/env.sh && python bench/faults.py [--trials 10]

- kill: a random robot process of a 4-robot multi-process run is SIGKILLed at a random
  moment; survived = the run completes with exactly that robot marked lost, no process left;
- loss: direct runs with 30 % radio loss on random seeds; survived = complete, one grid;
- signal: SIGINT or SIGTERM during a run; survived = exit 130/143 within 5 s, no process
  left, summary marked interrupted, bag readable and not truncated;
- rejoin: direct runs drawn at random (map, policy, search / patrol / targets, 2-12 robots,
  loss, delay) in which one robot, sometimes two, is lost at a random step, stage 1 included,
  and comes back later with its state or restarted with none (as a ROS robot process is);
  each is recorded. survived = the run ends as it should (complete, its patrol window done,
  or every target found) and `inspect` gives the summary's figures from the bag alone.
  Each run that did not is printed with what repeats it.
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

from trigrid_agent.robot import Robot
from trigrid_tools.bagfile import read
from trigrid_tools.inspect import report
from trigrid_world import engine
from trigrid_world.launcher import processes_of
from trigrid_world.params import RunParams
from trigrid_world.run_record import DirectRecorder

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


AGREE = ("consensus_steps", "search_steps", "lower_bound", "farthest_vertex", "lb_ratio",
         "visited_at_agreement", "vertices", "complete")


def rejoin_plan(rng: np.random.Generator) -> tuple[dict, dict[int, list[tuple[str, int]]]]:
    """A run's parameters and its faults: step -> [("lose" | "back" | "fresh", robot)]."""
    def pick(options: list):
        return options[int(rng.integers(len(options)))]

    policy = pick(["paper", "nearest", "spread", "split", "cycle", "targets"])
    kw = dict(map=pick(["apartment", "office", "corridors", "paper_like"]),
              robots=pick([2, 3, 5, 8, 12]), seed=int(rng.integers(1000)),
              policy=policy, message_loss=pick([0.0, 0.1, 0.3]), comm_delay=pick([0, 1, 3]),
              max_steps=8000)
    if policy == "cycle":
        kw.update(mode="patrol", patrol_steps=150)
    elif policy == "targets":
        kw.update(policy="split", targets=3)
    elif policy == "paper":
        kw.update(map="paper_like")      # paper's random walk outlasts max_steps elsewhere
    n = int(kw["robots"])
    plan: dict[int, list[tuple[str, int]]] = {}
    for victim in {int(rng.integers(1, n + 1)) for _ in range(1 + int(rng.random() < 0.5))}:
        lost = int(rng.integers(2, 120))
        plan.setdefault(lost, []).append(("lose", victim))
        if len(plan) == 1 or rng.random() < 0.5:  # the first robot lost always comes back
            how = "fresh" if rng.random() < 0.5 else "back"
            plan.setdefault(lost + int(rng.integers(3, 120)), []).append((how, victim))
    return kw, plan


def rejoin_trial(kw: dict, plan: dict[int, list[tuple[str, int]]]) -> str | None:
    """None if the run survived its faults, else what went wrong."""
    params = RunParams(**kw)
    world, robots = engine.build(params)
    with tempfile.TemporaryDirectory() as tmp:
        rec = DirectRecorder(Path(tmp) / "bag", world, params)
        with engine.collector_paused():
            while not world.done:
                ex = engine.step(world, robots)
                rec.step(world, ex.observations, ex.inboxes, ex.replies)
                for act, i in plan.get(world.k, ()):
                    if act == "lose" and i in world.live and len(world.live) > 1:
                        world.mark_lost(i)
                    elif act != "lose" and i in world.lost_at:
                        if act == "fresh":   # restarted: a new robot with the same id
                            robots[i] = Robot(i, params.robot_params(world.wmap), params.seed)
                        world.rejoin(i)
        s = world.summary()
        rec.close(s)
        run = read(Path(tmp) / "bag")
    run.summary = None
    rep = report(run)
    reason = s["end_reason"] or ""
    if not (s["complete"] or reason.startswith("patrol window") or "targets found" in reason):
        return f"ended {reason!r}, {s['covered_vertices']} of {s['vertices']} visited"
    wrong = {k: (s[k], rep[k]) for k in AGREE if s[k] != rep[k]}
    if params.mode == "patrol":
        idle = run.idleness(run.world_map())
        got = (round(float(np.mean(idle.average)), 6), float(max(idle.worst))) if (
            idle and idle.steps) else None
        if got != (s["idleness_average"], s["idleness_worst"]):
            wrong["idleness"] = ((s["idleness_average"], s["idleness_worst"]), got)
    return f"inspect disagrees (summary, bag): {wrong}" if wrong else None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--policy", default="paper", help="stage-2 policy of the runs (paper)")
    ap.add_argument("--rejoins", type=int, default=40,
                    help="runs with robots lost and rejoined (any policy; 0: none)")
    ap.add_argument("--only-rejoins", action="store_true",
                    help="run the rejoin campaign alone (no processes started)")
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    results: dict[str, list[bool]] = {}
    rejoin_rng = np.random.default_rng([2026, 12, 18])
    oks = []
    for _ in range(args.rejoins):
        kw, plan = rejoin_plan(rejoin_rng)
        why = rejoin_trial(kw, plan)
        if why:
            print(f"rejoin: {why}: RunParams(**{kw}), faults {plan}", flush=True)
        oks.append(why is None)
    results["lose and rejoin"] = oks
    if args.only_rejoins:
        return report_results(results)
    results["kill a robot"] = [kill_trial(rng, 100 + t, args.policy)
                               for t in range(args.trials)]
    results["30% radio loss"] = [
        (lambda w: w.summary()["complete"] and w.grid_spread() < 1e-4)(
            engine.run(RunParams(robots=int(rng.integers(2, 13)), seed=t, message_loss=0.3,
                                 policy=args.policy)))
        for t in range(2 * args.trials)]
    results["SIGINT/SIGTERM"] = [signal_trial(s) for s in
                                 [signal.SIGINT, signal.SIGTERM] * max(1, args.trials // 4)]
    return report_results(results)


def report_results(results: dict[str, list[bool]]) -> int:
    total = 0
    for name, oks in results.items():
        print(f"{name:16s} survived {sum(oks)}/{len(oks)}")
        total += len(oks) - sum(oks)
    return 1 if total else 0


if __name__ == "__main__":
    raise SystemExit(main())

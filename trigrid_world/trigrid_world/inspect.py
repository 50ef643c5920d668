"""`trigrid inspect BAG`: what a recorded run did, read from the bag alone."""

from __future__ import annotations

import json
from pathlib import Path

from .bagfile import BagRun, read

COVERAGE_MARKS = (0.25, 0.5, 0.75, 0.9, 1.0)


def report(run: BagRun) -> dict:
    last = run.steps[-1] if run.steps else None
    k1, kc = run.consensus_step, run.complete_step
    marks = {}
    for m in COVERAGE_MARKS:
        hit = next((s.step for s in run.steps if s.vertices and s.visited >= m * s.vertices), None)
        marks[f"{int(m * 100)}%"] = hit
    radio = {"outbox": 0, "inbox": 0}
    for topic, size in run.sizes.items():
        if topic.endswith("/radio/outbox"):
            radio["outbox"] += size
        elif topic.endswith("/radio/inbox"):
            radio["inbox"] += size
    events = [(s.step, e) for s in run.steps for e in s.events]
    robots = []
    for idx, rid in enumerate(run.robot_ids):
        robots.append({
            "id": rid,
            "path_length": round(last.path_lengths[idx], 3) if last and last.path_lengths else None,
            "first_visits": last.first_visits[idx] if last and last.first_visits else None,
            "lost": bool(last.lost[idx]) if last else None,
        })
    return {
        "bag": str(run.path),
        "truncated": run.truncated,
        "map": run.info["map"],
        "side": run.info["side"],
        "sensing_range": run.info["sensing_range"],
        "comm_range": run.info["comm_range"],
        "robots": len(run.robot_ids),
        "seed": run.info["seed"],
        "policy": run.info["policy"],
        "frames": run.info["frames"],
        "steps": last.step if last else 0,
        "consensus_steps": k1,
        "search_steps": (kc - k1) if (kc is not None and k1 is not None) else None,
        "complete": kc is not None,
        "vertices": last.vertices if last else 0,
        "visited": last.visited if last else 0,
        "coverage_reached_at": marks,
        "robot_stats": robots,
        "events": [{"step": k, "event": e} for k, e in events],
        "messages": dict(sorted(run.counts.items())),
        "radio_bytes": radio,
        "interrupted": bool(run.summary and run.summary.get("interrupted")),
    }


def render(r: dict) -> str:
    lines = [f"bag {r['bag']}"]
    if r["truncated"]:
        lines.append("TRUNCATED: the writer stopped before finishing the file; everything "
                     "below is what reached the disk. To make a complete bag that any rosbag2 "
                     f"reader opens: trigrid recover {r['bag']} --out DIR")
    lines.append(f"map {r['map']} (side {r['side']:g} m, rs {r['sensing_range']:g} m, "
                 f"rc {r['comm_range']:g} m), {r['robots']} robots, seed {r['seed']}, "
                 f"policy {r['policy']}, {r['frames']} frames")
    k1 = r["consensus_steps"]
    lines.append("stage 1: " + (f"one grid after {k1} steps" if k1 is not None
                                 else "never agreed on one grid"))
    if r["complete"]:
        lines.append(f"stage 2: search {r['search_steps']} steps: all {r['vertices']} vertices "
                     f"of T^ visited at step {k1 + r['search_steps']}")
    else:
        lines.append(f"stage 2: incomplete: {r['visited']}/{r['vertices']} vertices of T^ "
                     f"visited after {r['steps']} steps")
    marks = ", ".join(f"{m} at k={k}" for m, k in r["coverage_reached_at"].items() if k)
    lines.append(f"coverage: {marks or 'none'}")
    lines.append("robot  path [m]  first visits  lost")
    for s in r["robot_stats"]:
        lines.append(f"{s['id']:5d}  {s['path_length'] or 0:8.1f}  {s['first_visits'] or 0:12d}"
                     f"  {'yes' if s['lost'] else 'no'}")
    for e in r["events"]:
        lines.append(f"step {e['step']}: {e['event']}")
    lines.append("messages per topic:")
    width = max((len(t) for t in r["messages"]), default=0)
    for t, n in r["messages"].items():
        lines.append(f"  {t:<{width}}  {n:7d}")
    rb = r["radio_bytes"]
    lines.append(f"radio: {rb['outbox']} bytes sent, {rb['inbox']} bytes delivered")
    return "\n".join(lines)


def inspect(path: str | Path, as_json: bool = False, plot_dir: str | None = None) -> str:
    run = read(path)
    r = report(run)
    if plot_dir:
        from .plots import run_figures

        r["pictures"] = [str(p) for p in run_figures(run, Path(plot_dir))]
    if as_json:
        return json.dumps(r, indent=2)
    text = render(r)
    if plot_dir:
        text += "\npictures: " + ", ".join(r["pictures"])
    return text

"""`trigrid inspect BAG [BAG ...]`: what recorded runs did, read from their bags alone.

Everything here is recomputed from the recording (the lower bound too, from the recorded map
and the world states), so it checks the run's own summary rather than repeating it.
"""

from __future__ import annotations

import json
from pathlib import Path

from trigrid_world.world import bound_left, lb_ratio, vertex_distances

from .bagfile import BagRun, read

COVERAGE_MARKS = (0.25, 0.5, 0.75, 0.9, 1.0)


def bound(run: BagRun) -> dict:
    """lower_bound and farthest_vertex (e) from the bag, as the world works them out: T^
    rebuilt on the common grid from the live robots' positions at the consensus step, and
    the bound over the part of T^ not visited by then (robots that entered stage 2 before
    the last one did had searched it already, and so had a team that agreed again on
    another lattice)."""
    wmap = run.world_map()
    team = run.consensus_team(wmap)
    if team is None or run.consensus_step is None:
        return {"lower_bound": None, "farthest_vertex": None, "visited_at_agreement": None}
    ref, live = team
    dist = vertex_distances(wmap, ref, live)
    visited = run.visited_by(ref, dist, run.consensus_step)
    lb, far = bound_left(dist, visited, len(live))
    return {"lower_bound": lb, "farthest_vertex": far, "visited_at_agreement": len(visited)}


def radio(run: BagRun) -> dict:
    """Bytes on the robots' radio topics; per robot step is outbox bytes per outbox message."""
    out = {"outbox": 0, "outbox_messages": 0, "map_bytes": 0}
    for topic, size in run.sizes.items():
        if topic.endswith("/radio/outbox"):
            out["outbox"] += size
            out["outbox_messages"] += run.counts.get(topic, 0)
            out["map_bytes"] += run.map_bytes.get(topic, 0)
    n = out["outbox_messages"]
    out["per_robot_step"] = round(out["outbox"] / n, 3) if n else 0.0
    out["map_share"] = round(out["map_bytes"] / out["outbox"], 4) if out["outbox"] else 0.0
    return out


def report(run: BagRun) -> dict:
    last = run.steps[-1] if run.steps else None
    k1, kc = run.consensus_step, run.complete_step
    marks = {}
    for m in COVERAGE_MARKS:
        hit = next((s.step for s in run.steps if s.vertices and s.visited >= m * s.vertices), None)
        marks[f"{int(m * 100)}%"] = hit
    rb = radio(run)
    lb = bound(run)
    search = (kc - k1) if (kc is not None and k1 is not None) else None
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
        "search_steps": search,
        "lower_bound": lb["lower_bound"],
        "farthest_vertex": lb["farthest_vertex"],
        "visited_at_agreement": lb["visited_at_agreement"],
        "lb_ratio": lb_ratio(search, lb["lower_bound"]),
        "complete": kc is not None,
        "vertices": last.vertices if last else 0,
        "visited": last.visited if last else 0,
        "coverage_reached_at": marks,
        "robot_stats": robots,
        "events": [{"step": k, "event": e} for k, e in events],
        "messages": dict(sorted(run.counts.items())),
        "radio_bytes": rb,
        "radio_bytes_per_robot_step": rb["per_robot_step"],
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
    if r["lower_bound"] is not None:
        ratio = f"; search / bound = {r['lb_ratio']:.2f}" if r["lb_ratio"] is not None else ""
        left = r["vertices"] - r["visited_at_agreement"]
        lines.append(f"lower bound: {r['lower_bound']} steps (max of ceil(U / n) over the U = "
                     f"{left} vertices of T^ unvisited when the team agreed, and the farthest "
                     f"of them, {r['farthest_vertex']} steps away){ratio}")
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
    lines.append(f"radio: {rb['outbox']} bytes sent; "
                 f"{rb['per_robot_step']:.1f} bytes per robot per step, "
                 f"{100 * rb['map_share']:.1f}% of them map fragments")
    return "\n".join(lines)


def compare(reports: list[dict]) -> str:
    """One line per bag, side by side: the figures that tell policies apart."""
    lines = ["policy     robots  seed  search  bound  lb_ratio  bytes/robot/step  bag"]
    for r in reports:
        search = r["search_steps"] if r["search_steps"] is not None else "-"
        bound = r["lower_bound"] if r["lower_bound"] is not None else "-"
        ratio = f"{r['lb_ratio']:.2f}" if r["lb_ratio"] is not None else "-"
        lines.append(f"{r['policy']:<9s}  {r['robots']:6d}  {r['seed']:4d}  {search!s:>6}  "
                     f"{bound!s:>5}  {ratio:>8}  {r['radio_bytes_per_robot_step']:16.1f}  "
                     f"{r['bag']}")
    return "\n".join(lines)


def inspect_many(paths: list[str | Path], as_json: bool = False,
                 plot_dir: str | None = None) -> str:
    """Several bags: each one's report, a comparison, and coverage_compare.png in plot_dir."""
    if len(paths) == 1:
        return inspect(paths[0], as_json, plot_dir)
    runs = [read(p) for p in paths]
    reports = [report(run) for run in runs]
    pictures = []
    if plot_dir:
        from .plots import coverage_compare_figure

        Path(plot_dir).mkdir(parents=True, exist_ok=True)
        pictures = [str(coverage_compare_figure(runs, Path(plot_dir) / "coverage_compare.png"))]
    if as_json:
        return json.dumps({"runs": reports, "pictures": pictures}, indent=2)
    text = "\n\n".join(render(r) for r in reports) + "\n\n" + compare(reports)
    if pictures:
        text += "\npictures: " + ", ".join(pictures)
    return text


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

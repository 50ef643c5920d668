"""Pictures of a recorded run (the paper's Fig. 2 and 3, coverage, consensus) and of a sweep
(Fig. 4). Everything is drawn from a bag or a sweep CSV, never from a live run."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from trigrid_agent.grid import Grid, neighbours
from trigrid_world.mapfile import WorldMap
from trigrid_world.world import vertex_set

from .bagfile import BagRun
from .sweep import completed

COLOURS = plt.get_cmap("tab20").colors


def _colour(i: int) -> tuple:
    return COLOURS[(2 * (i - 1)) % 20 if i <= 10 else (2 * (i - 11) + 1) % 20]


def _map(run: BagRun) -> WorldMap:
    return run.world_map()


def _common_grid(run: BagRun, wmap: WorldMap) -> tuple[Grid, set] | None:
    team = run.consensus_team(wmap)
    if team is None:
        return None
    ref, live = team
    return ref, vertex_set(wmap, ref, live)


def _draw_world(ax: Axes, wmap: WorldMap, grid: tuple[Grid, set] | None) -> None:
    x, y = wmap.boundary.exterior.xy
    ax.fill(x, y, color="#f6f6f2", zorder=0)
    ax.plot(x, y, color="black", lw=1.2, zorder=1)
    for o in wmap.obstacles:
        ox, oy = o.exterior.xy
        ax.fill(ox, oy, color="#9a9a9a", zorder=1)
    if grid is not None:
        ref, labels = grid
        segs = []
        for lb in labels:
            a = ref.vertex(lb)
            for n in neighbours(lb):
                if n in labels and n > lb:
                    segs.append((a, ref.vertex(n)))
        for a, b in segs:
            ax.plot((a[0], b[0]), (a[1], b[1]), color="#c8c8c8", lw=0.4, ls=":", zorder=2)
        pts = np.array([ref.vertex(lb) for lb in labels])
        if len(pts):
            ax.scatter(pts[:, 0], pts[:, 1], s=2, color="#8a8a8a", zorder=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _robots(ax: Axes, run: BagRun, positions: np.ndarray, marker: str = "o") -> None:
    for idx, rid in enumerate(run.robot_ids):
        ax.scatter(*positions[idx], s=60, marker=marker, color=_colour(rid),
                   edgecolor="black", lw=0.6, zorder=5, label=f"robot {rid}")
        ax.annotate(str(rid), positions[idx], xytext=(4, 4), textcoords="offset points",
                    fontsize=7, zorder=6)


def _title(run: BagRun) -> str:
    return f"{run.info['map']}, {len(run.robot_ids)} robots, seed {run.info['seed']}"


def positions_figure(run: BagRun, path: Path) -> Path:
    """Fig. 2: positions at k = 0 and at the end of stage 1."""
    wmap = _map(run)
    grid = _common_grid(run, wmap)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    _draw_world(axes[0], wmap, None)
    _robots(axes[0], run, run.initial_positions())
    axes[0].set_title("(a) initial positions, k = 0")
    _draw_world(axes[1], wmap, grid)
    k = run.consensus_step
    if k is not None:
        _robots(axes[1], run, run.steps[k - 1].positions)
        axes[1].set_title(f"(b) after stage 1 (eq. 1-2), k = {k}: on the common grid")
    else:
        axes[1].set_title("(b) stage 1 never agreed")
    if len(run.robot_ids) <= 15:
        axes[0].legend(loc="upper left", fontsize=7, ncol=2)
    fig.suptitle(f"Robots' locations — {_title(run)}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def trajectories_figure(run: BagRun, path: Path) -> Path:
    """Fig. 3: each robot's stage-2 trajectory and all of them together."""
    wmap = _map(run)
    grid = _common_grid(run, wmap)
    n = len(run.robot_ids)
    panels = n + 1 if n <= 8 else 1
    cols = min(panels, 3)
    rows = -(-panels // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.4 * rows), squeeze=False,
                             constrained_layout=True)
    k0 = (run.consensus_step or 1) - 1
    track = np.array([s.positions for s in run.steps[k0:]])  # (steps, robots, 2)

    def draw(ax: Axes, which: list[int], title: str) -> None:
        _draw_world(ax, wmap, grid)
        for idx, rid in enumerate(run.robot_ids):
            if rid not in which:
                continue
            ax.plot(track[:, idx, 0], track[:, idx, 1], color=_colour(rid), lw=0.9,
                    alpha=0.85, zorder=3, label=f"robot {rid}")
            ax.scatter(*track[0, idx], s=30, color=_colour(rid), edgecolor="black", zorder=5)
            ax.scatter(*track[-1, idx], s=40, marker="s", color=_colour(rid),
                       edgecolor="black", zorder=5)
        ax.set_title(title, fontsize=10)

    flat = axes.ravel()
    if panels > 1:
        for j, rid in enumerate(run.robot_ids):
            draw(flat[j], [rid], f"({chr(97 + j)}) robot {rid}'s trajectory")
    draw(flat[panels - 1], run.robot_ids,
         f"({chr(97 + panels - 1)}) all robots' trajectories" if panels > 1 else
         "all robots' trajectories")
    if n <= 15:
        flat[panels - 1].legend(loc="upper left", fontsize=7, ncol=2)
    for ax in flat[panels:]:
        ax.axis("off")
    end = run.complete_step
    fig.suptitle(f"Trajectories in stage 2 (eq. 4-5), circle start, square end — {_title(run)}"
                 + (f"; all of T^ visited at k = {end}" if end else ""))
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def coverage_figure(run: BagRun, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    steps = [s.step for s in run.steps]
    ax.plot(steps, [100 * s.coverage for s in run.steps], color="tab:blue")
    if run.consensus_step:
        ax.axvline(run.consensus_step, color="gray", ls="--", lw=0.8, label="stage 1 over")
        ax.legend(loc="lower right")
    ax.set_xlabel("step k")
    ax.set_ylabel("vertices of T^ visited [%]")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    ax.set_title(f"Coverage — {_title(run)}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _label(run: BagRun, runs: list[BagRun]) -> str:
    """Policy and team size, and whatever else differs between the runs compared."""
    text = f"{run.info['policy']}, {len(run.robot_ids)} robots"
    for key, fmt in (("seed", "seed {}"), ("map", "{}")):
        if len({r.info[key] for r in runs}) > 1:
            text += ", " + fmt.format(run.info[key])
    if run.complete_step is None:
        text += " (incomplete)"
    return text


def coverage_compare_axes(ax: Axes, runs: list[BagRun]) -> None:
    """Coverage against stage-2 steps, one line per run: a slow policy's long tail shows as a
    line that creeps towards 100 % long after the others got there."""
    for j, run in enumerate(runs):
        k1 = run.consensus_step
        if k1 is None:
            continue
        part = [s for s in run.steps if s.step >= k1]
        ax.plot([s.step - k1 for s in part], [100 * s.coverage for s in part], lw=1.3,
                color=plt.get_cmap("tab10")(j % 10), label=_label(run, runs))
    ax.set_xlabel("stage-2 step (k minus the consensus step)")
    ax.set_ylabel("vertices of T^ visited [%]")
    ax.set_ylim(0, 102)
    ax.set_xlim(left=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    maps = sorted({r.info["map"] for r in runs})
    ax.set_title(f"Coverage over time — {', '.join(maps)}")


def coverage_compare_figure(runs: list[BagRun], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    coverage_compare_axes(ax, runs)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def consensus_figure(run: BagRun, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    end = run.consensus_step or len(run.steps)
    part = run.steps[: max(end + 3, 5)]
    steps = [s.step for s in part]
    floor = 1e-17
    ax.semilogy(steps, [max(s.theta_spread, floor) for s in part], marker=".",
                label="heading spread max|θi − θj| (mod 60°) [rad]")
    ax.semilogy(steps, [max(s.q_spread / run.info["side"], floor) for s in part], marker=".",
                label="max|qi − qj| [grid sides]")
    if run.consensus_step:
        ax.axvline(run.consensus_step, color="gray", ls="--", lw=0.8)
    ax.set_xlabel("step k")
    ax.set_ylabel("disagreement (world frame)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(f"Stage-1 consensus — {_title(run)}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def patrol_figure(run: BagRun, path: Path) -> Path | None:
    """A patrol: each vertex's idleness averaged over the window after first coverage, as a
    heat map on the grid, and the average and worst idleness over time, per |T^|/n."""
    wmap = _map(run)
    idle = run.idleness(wmap)
    if idle is None or not idle.steps:
        return None
    unit = len(idle.labels) / len(run.robot_ids)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 9), constrained_layout=True,
                                      height_ratios=(3, 2))
    _draw_world(top, wmap, None)
    pts = np.array([idle.grid.vertex(lb) for lb in idle.labels])
    dots = top.scatter(pts[:, 0], pts[:, 1], c=idle.per_vertex / unit, cmap="viridis", s=18,
                       zorder=3)
    fig.colorbar(dots, ax=top, label="mean idleness [|T^|/n steps]")
    top.set_title(f"Idleness per vertex over {len(idle.steps)} steps — {_title(run)}, "
                  f"policy {run.info['policy']}")
    bottom.plot(idle.steps, np.array(idle.average) / unit, label="average over T^")
    bottom.plot(idle.steps, np.array(idle.worst) / unit, label="worst vertex")
    bottom.axhline(0.5, color="black", ls="--", lw=0.8,
                   label="evenly spaced on a Hamiltonian cycle: average 0.5, worst 1.0")
    bottom.axhline(1.0, color="black", ls="--", lw=0.8)
    bottom.set_xlabel("step k")
    bottom.set_ylabel("idleness [|T^|/n steps]")
    bottom.grid(alpha=0.3)
    bottom.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def targets_figure(run: BagRun, path: Path) -> Path | None:
    """A target search: the trajectories, faint, and each target with the step it was found
    and the robot that found it."""
    last = run.steps[-1] if run.steps else None
    if last is None or not len(last.targets):
        return None
    wmap = _map(run)
    fig, ax = plt.subplots(figsize=(8, 6), constrained_layout=True)
    _draw_world(ax, wmap, None)
    track = np.array([s.positions for s in run.steps])
    for idx, rid in enumerate(run.robot_ids):
        ax.plot(track[:, idx, 0], track[:, idx, 1], color=_colour(rid), lw=0.7, alpha=0.45,
                zorder=3)
    for (x, y), k, by in zip(last.targets, last.target_found_step, last.target_found_by,
                             strict=True):
        found = k >= 0
        ax.scatter([x], [y], marker="*", s=220, zorder=6, edgecolor="black",
                   color=_colour(by) if found else "white")
        ax.annotate(f"step {k}, robot {by}" if found else "not found", (x, y),
                    xytext=(6, 6), textcoords="offset points", fontsize=8, zorder=7)
    ax.set_title(f"Targets and when they were found — {_title(run)}, "
                 f"policy {run.info['policy']}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run_figures(run: BagRun, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    figures = [
        positions_figure(run, out / "fig2_positions.png"),
        trajectories_figure(run, out / "fig3_trajectories.png"),
        coverage_figure(run, out / "coverage.png"),
        consensus_figure(run, out / "consensus.png"),
    ]
    if run.mode == "patrol":
        figures.append(patrol_figure(run, out / "idleness.png"))
    figures.append(targets_figure(run, out / "targets.png"))
    return [f for f in figures if f is not None]


def _median_curves(ax: Axes, rows: list[dict], column: str, label: str = "",
                   ls: str = "-") -> int:
    """One median curve with its interquartile band per policy of `column` against the robot
    count; returns how many rows had no value (incomplete runs)."""
    from .sweep import policies_of

    ns = sorted({int(r["robots"]) for r in rows})
    fail = 0
    for j, policy in enumerate(policies_of(rows)):
        colour = plt.get_cmap("tab10")(j % 10)
        mine = [r for r in rows if r["policy"] == policy]
        xs, med, q1, q3 = [], [], [], []
        for n in ns:
            sel = [r for r in mine if int(r["robots"]) == n]
            values = [float(r[column]) for r in sel
                      if r.get(column) not in (None, "") and (column != "search_steps"
                                                              or completed(r))]
            fail += len(sel) - len(values)
            if values:
                q = np.percentile(values, [25, 50, 75])
                xs.append(n)
                q1.append(q[0])
                med.append(q[1])
                q3.append(q[2])
        ax.fill_between(xs, q1, q3, color=colour, alpha=0.2, lw=0)
        ax.plot(xs, med, marker="o", ms=4, color=colour, ls=ls,
                label=f"{policy}{label}: median, IQR band")
    ax.set_xticks(ns)
    ax.set_xlabel("number of robots")
    ax.grid(alpha=0.3)
    return fail


def _incomplete(ax: Axes, fail: int, what: str = "incomplete runs") -> None:
    if fail:
        ax.text(0.99, 0.70, f"{what}: {fail}", transform=ax.transAxes, ha="right", va="top",
                color="tab:red")


def sweep_axes(ax: Axes, rows: list[dict], title: str) -> None:
    """Fig. 4: search duration vs number of robots, one median curve and interquartile band
    per policy, and the median lower bound (dashed): how far each policy is from the best any
    team could do."""
    fail = _median_curves(ax, rows, "search_steps")
    # the bound depends on the starts, not the policy: one value per (robots, seed)
    bounds: dict[int, dict[int, int]] = {}
    for r in rows:
        if r.get("lower_bound") not in (None, ""):
            bounds.setdefault(int(r["robots"]), {})[int(r["seed"])] = int(r["lower_bound"])
    lb_ns = sorted(n for n in bounds if bounds[n])
    if lb_ns:
        ax.plot(lb_ns, [float(np.median(list(bounds[n].values()))) for n in lb_ns], ls="--",
                color="black", lw=1.2, label="lower bound (median)")
    ax.set_ylabel("search duration [stage-2 steps]")
    ax.legend(fontsize=8)
    _incomplete(ax, fail)
    ax.set_title(title)


def patrol_axes(avg: Axes, worst: Axes, rows: list[dict], title: str) -> None:
    """A patrol sweep: average and worst idleness per |T^|/n against the robot count, with
    what n robots evenly spaced on a Hamiltonian cycle would give (0.5 and 1.0)."""
    for ax, column, ref, what in ((avg, "idleness_average_norm", 0.5, "average"),
                                  (worst, "idleness_worst_norm", 1.0, "worst")):
        fail = _median_curves(ax, rows, column)
        ax.axhline(ref, ls="--", color="black", lw=1.0,
                   label=f"evenly spaced on a Hamiltonian cycle ({ref:g})")
        ax.set_ylabel(f"{what} idleness [|T^|/n steps]")
        ax.legend(fontsize=8)
        _incomplete(ax, fail, "runs without a patrol window")
    avg.set_title(title)


def targets_axes(ax: Axes, rows: list[dict], title: str) -> None:
    """A target-search sweep: stage-2 steps until every target was found, and until every
    robot knew (dotted), against the robot count."""
    fail = _median_curves(ax, rows, "targets_found_steps", ", all found")
    _median_curves(ax, rows, "targets_known_steps", ", all known to all", ls=":")
    ax.set_ylabel("stage-2 steps")
    ax.legend(fontsize=8)
    _incomplete(ax, fail, "runs with a target not found")
    ax.set_title(title)


def sweep_figure(rows: list[dict], path: Path, title: str, mode: str = "search") -> Path:
    if mode == "patrol":
        fig, (a, b) = plt.subplots(2, 1, figsize=(7.5, 7.5), constrained_layout=True,
                                   sharex=True)
        patrol_axes(a, b, rows, title)
    else:
        fig, ax = plt.subplots(figsize=(7.5, 4.5), constrained_layout=True)
        (targets_axes if mode == "targets" else sweep_axes)(ax, rows, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def map_figure(wmap: WorldMap, path: Path, occupancy_values: np.ndarray | None = None,
               resolution: float = 0.0, pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
               ) -> Path:
    """W as trigrid searches it, over the occupancy image it came from (if any), with the
    vertices of one grid of the map's side: what a run on this map will cover."""
    fig, ax = plt.subplots(figsize=(9, 7))
    if occupancy_values is not None:
        h, w = occupancy_values.shape
        shade = np.where(occupancy_values == 0, 1.0,
                         np.where(occupancy_values < 0, 0.75, 1.0 - occupancy_values / 100.0))
        ox, oy, _ = pose
        ax.imshow(shade[::-1], cmap="gray", vmin=0, vmax=1, origin="upper", zorder=0,
                  extent=(ox, ox + w * resolution, oy, oy + h * resolution),
                  interpolation="nearest")
    from shapely.geometry import Point

    for ring in [wmap.free.exterior, *wmap.free.interiors]:
        x, y = ring.xy
        ax.plot(x, y, color="tab:red", lw=0.9, zorder=3)
    minx, miny, _, _ = wmap.free.bounds
    grid = Grid(0.0, minx, miny, wmap.side)
    cx, cy = wmap.free.representative_point().coords[0]
    start = grid.label((cx, cy))
    labels = {start}
    todo = [start]
    while todo:                              # the vertices joined to W's interior point
        u = todo.pop()
        for v in neighbours(u):
            if v not in labels and wmap.free.covers(Point(grid.vertex(v))):
                labels.add(v)
                todo.append(v)
    pts = np.array([grid.vertex(lb) for lb in labels])
    ax.scatter(pts[:, 0], pts[:, 1], s=3, color="tab:blue", zorder=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{wmap.name}: W (red) and about {len(pts)} vertices of a grid of side "
                 f"{wmap.side:g} m (blue)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

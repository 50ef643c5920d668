"""Reading a recorded run back: the rosbag2 directory or its bare .mcap, even a truncated one.

It reads the MCAP records in order (no index needed), so a bag whose writer was killed still
yields every chunk that reached the disk; `truncated` says whether the file ended early.
Only the run-level topics are decoded; the rest are counted.
"""

from __future__ import annotations

import functools
import json
import struct
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from trigrid_agent import topics, wire_size
from trigrid_agent.grid import Grid, Label
from trigrid_agent.grid import Point as XY
from trigrid_agent.messages import SEARCH
from trigrid_world.mapfile import WorldMap, parse


class BagError(ValueError):
    """The path is not a trigrid bag (message says what to do)."""


@dataclass
class Step:
    step: int
    positions: np.ndarray          # (robots, 2), world frame
    stages: tuple[int, ...]
    lost: tuple[bool, ...]
    grid_theta: tuple[float, ...]
    grid_q: np.ndarray
    theta_spread: float
    q_spread: float
    vertices: int
    visited: int
    coverage: float
    first_visits: tuple[int, ...]
    path_lengths: tuple[float, ...]
    events: tuple[str, ...]
    targets: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # world frame
    target_found_step: tuple[int, ...] = ()   # -1: not yet
    target_found_by: tuple[int, ...] = ()     # 0: not yet


@dataclass
class Idleness:
    """A patrol's idleness per step after first coverage, and each vertex's mean over them."""

    grid: Grid                    # the common grid, world frame
    labels: list[Label]           # T^
    steps: list[int]
    average: list[float]          # mean over T^ of the steps since the last visit
    worst: list[float]            # the largest such value
    per_vertex: np.ndarray        # each vertex's idleness averaged over the steps


@dataclass
class BagRun:
    path: Path
    info: dict = field(default_factory=dict)
    robot_ids: list[int] = field(default_factory=list)
    steps: list[Step] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    sizes: dict[str, int] = field(default_factory=dict)
    map_bytes: dict[str, int] = field(default_factory=dict)  # outboxes: map fragments' share
    summary: dict | None = None
    truncated: bool = False

    @property
    def consensus_step(self) -> int | None:
        """The step after which every robot was in stage 2 on one grid, the grid T^ ended on
        (a team that moved to another lattice agreed again then)."""
        return self._team.consensus_step

    @property
    def complete_step(self) -> int | None:
        """The first step at which T^ was covered (since its vertices last changed)."""
        since = self._team.since
        if since is None:
            return None
        return next((s.step for s in self.steps
                     if s.step >= since and s.vertices and s.visited >= s.vertices), None)

    @functools.cached_property
    def _team(self) -> Team:
        """The world's rule for T^'s grid, replayed from the recorded grids alone: built on
        the team's grid at the first step with a T^, then following the team whenever all
        live robots stand on one grid again that is not T^'s (world.World._follow_team)."""
        from trigrid_world.world import moved_vertices, regrid, team_grid, vertex_set

        out = Team()
        side = float(self.info.get("side", 1.0))
        wmap: WorldMap | None = None
        vertices: set[Label] = set()
        last = None
        for s in self.steps:
            now = (s.grid_theta, s.grid_q.tobytes(), s.stages, s.lost)
            if now == last:
                continue  # nothing the rule reads changed since the step before
            last = now
            grids = [Grid(t, float(q[0]), float(q[1]), side)
                     for t, q in zip(s.grid_theta, s.grid_q, strict=True)]
            team = team_grid(grids, s.stages, [not lost for lost in s.lost])
            live = [(float(p[0]), float(p[1]))
                    for p, lost in zip(s.positions, s.lost, strict=True) if not lost]
            if out.grid is None:
                if s.vertices > 0 and team is not None:
                    out.grid, out.starts = team, live
                    out.consensus_step = out.since = s.step
                else:
                    last = None  # T^ comes with a step's counts: look again next step
                continue
            if team is None or (kind := regrid(out.grid, team)) is None:
                continue
            wmap = wmap or self.world_map()
            if not vertices:
                vertices = vertex_set(wmap, out.grid, out.starts)
            if kind == "new":
                out.starts, out.consensus_step = live, s.step
            new = vertex_set(wmap, team, out.starts)
            if kind == "new" or moved_vertices(out.grid, vertices, team) != new:
                out.since = s.step
            out.grid, vertices = team, new
        return out

    @property
    def mode(self) -> str:
        return str(self.info.get("params", {}).get("mode", "search"))

    def idleness(self, wmap: WorldMap) -> Idleness | None:
        """A patrol's idleness recomputed from the recorded positions alone: a robot in stage
        2 visits the vertex of T^ it stands on (within COVER_TOL sides) at each step, and
        after T^ was first covered every step scores each vertex's steps since its last
        visit. None if stage 1 never ended or T^ was never covered."""
        from trigrid_world.world import vertex_set

        team, kc = self.consensus_team(wmap), self.complete_step
        if team is None or kc is None:
            return None
        ref, live = team
        labels = sorted(vertex_set(wmap, ref, live))
        index = {lb: j for j, lb in enumerate(labels)}
        last = np.zeros(len(labels))
        out = Idleness(ref, labels, [], [], [], np.zeros(len(labels)))
        for s, seen in self._visits(ref, index):
            for lb in seen:
                last[index[lb]] = s.step
            if s.step > kc:
                idle = s.step - last
                out.steps.append(s.step)
                out.average.append(float(idle.mean()))
                out.worst.append(float(idle.max()))
                out.per_vertex += idle
        if out.steps:
            out.per_vertex /= len(out.steps)
        return out

    def visited_by(self, ref: Grid, vertices: Collection[Label], step: int) -> set[Label]:
        """The vertices of `vertices` a live stage-2 robot stood on up to `step`."""
        seen: set[Label] = set()
        for s, labels in self._visits(ref, vertices):
            if s.step > step:
                break
            seen.update(labels)
        return seen

    def _visits(self, ref: Grid, vertices: Collection[Label]) -> Iterator[tuple[Step, list[Label]]]:
        """Each step with the vertices of `vertices` (labels of `ref`) its live stage-2 robots
        stand on (within COVER_TOL sides): the world's visits, replayed."""
        from trigrid_world.world import standing_on

        for s in self.steps:
            yield s, [lb for p, stage, lost in zip(s.positions, s.stages, s.lost, strict=True)
                      if stage == SEARCH and not lost
                      and (lb := standing_on(ref, (float(p[0]), float(p[1])))) in vertices]

    def initial_positions(self) -> np.ndarray:
        return self.steps[0].positions

    def world_map(self) -> WorldMap:
        """The map as the run used it: the recorded YAML with the recorded ranges."""
        return parse(self.info["map_yaml"], self.info["map"]).with_params(
            self.info["side"], self.info["sensing_range"], self.info["comm_range"])

    def consensus_team(self, wmap: WorldMap) -> tuple[Grid, list[XY]] | None:
        """The grid (world frame) T^ ended on and the live robots' positions it was built
        from, as the world took them; None if stage 1 never ended. (`wmap` is the run's.)"""
        team = self._team
        return None if team.grid is None else (team.grid, team.starts)


@dataclass
class Team:
    """What T^ was built on: the team's grid, where the robots stood, the consensus step,
    and the step since which T^'s vertices have not changed."""

    grid: Grid | None = None
    starts: list[XY] = field(default_factory=list)
    consensus_step: int | None = None
    since: int | None = None


def mcap_path(path: Path) -> Path:
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if not files:
            raise BagError(f"{path} holds no .mcap file: give a trigrid run's bag directory "
                           "or its .mcap file")
        return files[0]
    if path.is_file():
        if path.suffix != ".mcap":
            raise BagError(f"{path} is not an .mcap file: give a run's bag directory or .mcap")
        return path
    raise BagError(f"no bag at {path}: give a run's bag directory (runs/<name>/bag) or its .mcap")


def _records(file: Path):
    """MCAP records in file order, stopping quietly where a killed writer left off."""
    with file.open("rb") as fh:
        try:
            yield from StreamReader(fh, skip_magic=False, emit_chunks=False).records
        except (McapError, EOFError, ValueError, OSError, struct.error):
            return


def recover(path: str | Path, out: str | Path) -> tuple[Path, int]:
    """Copy every message that reached the disk into a complete, indexed rosbag2 directory."""
    from trigrid_world.recorder import BagRecorder

    src = mcap_path(Path(path))
    dst = BagRecorder(Path(out))
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    n = 0
    for record in _records(src):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
            schema = schemas[record.schema_id]
            dst.add_recorded_topic(record.topic, schema.name, schema.data,
                                   record.metadata.get("offered_qos_profiles", ""))
        elif isinstance(record, Message) and record.channel_id in channels:
            dst.write(channels[record.channel_id].topic, record.data, record.log_time)
            n += 1
    if n == 0:
        dst.close()
        raise BagError(f"{src} holds no readable message")
    return dst.close(), n


def _step(m) -> Step:
    return Step(
        step=m.step,
        positions=np.array([[p.x, p.y] for p in m.positions], dtype=float).reshape(-1, 2),
        stages=tuple(bytes(m.stages)) if isinstance(m.stages, (bytes, bytearray))
        else tuple(m.stages),
        lost=tuple(m.lost),
        grid_theta=tuple(m.grid_theta),
        grid_q=np.array([[p.x, p.y] for p in m.grid_q], dtype=float).reshape(-1, 2),
        theta_spread=m.theta_spread,
        q_spread=m.q_spread,
        vertices=m.vertices,
        visited=m.visited,
        coverage=m.coverage,
        first_visits=tuple(m.first_visits),
        path_lengths=tuple(m.path_lengths),
        events=tuple(m.events),
        # bags recorded before target search have none of these fields
        targets=np.array([[p.x, p.y] for p in getattr(m, "targets", ())],
                         dtype=float).reshape(-1, 2),
        target_found_step=tuple(getattr(m, "target_found_step", ())),
        target_found_by=tuple(getattr(m, "target_found_by", ())),
    )


def read(path: str | Path) -> BagRun:
    file = mcap_path(Path(path))
    run = BagRun(path=file)
    decoders = DecoderFactory()
    cache: dict[int, object] = {}
    complete = False
    wanted = {topics.RUN_INFO, topics.WORLD_STATE, topics.SUMMARY}
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with file.open("rb") as fh:
        try:
            for record in StreamReader(fh, skip_magic=False, emit_chunks=False).records:
                if isinstance(record, Footer):
                    complete = True
                if isinstance(record, Schema):
                    schemas[record.id] = record
                    continue
                if isinstance(record, Channel):
                    channels[record.id] = record
                    continue
                if not isinstance(record, Message) or record.channel_id not in channels:
                    continue
                message, channel = record, channels[record.channel_id]
                schema = schemas.get(channel.schema_id)
                t = channel.topic
                run.counts[t] = run.counts.get(t, 0) + 1
                run.sizes[t] = run.sizes.get(t, 0) + len(message.data)
                if t.endswith("/radio/outbox"):
                    try:
                        extra = wire_size.raw_map_bytes(message.data)
                    except (ValueError, struct.error):
                        extra = 0  # not the RadioBatch layout: count its bytes, not its map
                    run.map_bytes[t] = run.map_bytes.get(t, 0) + extra
                if t not in wanted or schema is None:
                    continue
                if schema.id not in cache:
                    cache[schema.id] = decoders.decoder_for(channel.message_encoding, schema)
                msg = cache[schema.id](message.data)  # type: ignore[operator]
                if t == topics.WORLD_STATE:
                    run.steps.append(_step(msg))
                elif t == topics.RUN_INFO:
                    run.info = {
                        "map": msg.map_name, "map_yaml": msg.map_yaml, "side": msg.side,
                        "sensing_range": msg.sensing_range, "comm_range": msg.comm_range,
                        "robots": msg.robots, "seed": msg.seed, "policy": msg.policy,
                        "frames": msg.frames, "params": json.loads(msg.config_json or "{}"),
                    }
                else:
                    run.summary = json.loads(msg.summary_json)
        except (McapError, EOFError, ValueError, OSError, struct.error) as exc:
            if not run.counts:
                raise BagError(f"{file} is not a readable MCAP file ({exc})") from None
    run.truncated = not complete
    if not run.info:
        raise BagError(f"{file} has no /trigrid/run_info: it is not a trigrid run's bag")
    run.robot_ids = list(range(1, int(run.info["robots"]) + 1))
    return run

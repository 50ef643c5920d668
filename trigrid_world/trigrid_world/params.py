"""Run parameters: one definition behind the CLI options, the ROS parameters and the YAML
parameter files, so every path builds the same world and the same robots from them."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from trigrid_agent import policy as policies
from trigrid_agent.parameters import param
from trigrid_agent.robot import MODES, RobotParams

from .mapfile import MapError, WorldMap, check_enough_vertices, load
from .world import WorldConfig


@dataclass(frozen=True)
class RunParams:
    """A run: the world node's ROS parameters (read-only, with these descriptions and
    ranges), the CLI's options and the YAML parameter files, all from these fields."""

    map: str = param("paper_like", "embedded map name, map YAML path (trigrid or nav2 "
                     "map_server)")
    robots: int = param(3, "team size n", 1, 200)
    seed: int = param(0, "seed of everything random: starts, frames, theta(0), choices",
                      0, 2**62)
    policy: str = param("paper", "stage-2 policy: " + ", ".join(policies.POLICIES))
    side: float = param(0.0, "grid side r, metres; 0: the map's", 0.0, 1e6)
    sensing_range: float = param(0.0, "rs, metres; 0: the map's", 0.0, 1e6)
    comm_range: float = param(0.0, "rc, metres (rc >= sqrt(3) rs); 0: the map's", 0.0, 1e6)
    frames: str = param("private", "private: a frame per robot; shared: one, for debugging")
    max_steps: int = param(20000, "give up after this many steps", 1, 10_000_000)
    consensus_tolerance: float = param(
        1e-6, "stage 1 ends when theta and q moved less than this", 0.0, 0.1)
    agree_steps: int = param(3, "steps within the tolerance before stage 2", 1, 1000)
    isolation_steps: int = param(
        10, "stage-1 steps hearing nobody before a robot freezes its own grid", 1, 100000)
    message_loss: float = param(0.0, "probability that the radio drops a message", 0.0, 1.0)
    comm_delay: int = param(0, "radio delay in steps", 0, 1000)
    mode: str = param("search", "search (stop rule, eq. 5) or patrol (no stop rule)")
    patrol_steps: int = param(0, "patrol: steps after T^ was first covered; 0: 20 ceil(|T^|/n)",
                              0, 10_000_000)
    targets: int = param(0, "search for this many hidden targets, random on T^ (a map with "
                         "its own targets: their number)", 0, 1_000_000)

    def __post_init__(self) -> None:
        # Checked here, not only when robots are built, so that a world node started with an
        # unknown policy refuses at once instead of waiting for robots that would refuse.
        try:
            policies.check(self.policy, self.mode if self.mode in MODES else None)
        except ValueError as exc:
            raise MapError(str(exc)) from None

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_mapping(cls, data: dict[str, Any]) -> RunParams:
        known = {f.name: f for f in fields(cls)}
        unknown = set(data) - set(known)
        if unknown:
            raise MapError(f"unknown run parameters {sorted(unknown)}")
        out: dict[str, Any] = {}
        for key, value in data.items():
            want = type(getattr(cls(), key))
            if want is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            if want is float and isinstance(value, str):
                try:  # YAML 1.1 reads 1e-6 (no dot) as a string
                    value = float(value)
                except ValueError:
                    pass
            if not isinstance(value, want) or isinstance(value, bool) != (want is bool):
                raise MapError(f"parameter {key} must be {want.__name__}, got {value!r}")
            out[key] = value
        return cls(**out)

    def world_map(self) -> WorldMap:
        wmap = load(self.map).with_params(
            self.side or None, self.sensing_range or None, self.comm_range or None
        )
        check_enough_vertices(wmap, self.targets)
        if wmap.targets and self.targets not in (0, len(wmap.targets)):
            raise MapError(f"map {wmap.name} places its own {len(wmap.targets)} targets: drop "
                           "--targets, or use a map without targets")
        if wmap.targets and self.mode == "patrol":
            raise MapError(f"map {wmap.name} places targets, which are for a search: a patrol "
                           "never stops (use --mode search)")
        return wmap

    def world_config(self) -> WorldConfig:
        return WorldConfig(
            robots=self.robots,
            seed=self.seed,
            frames=self.frames,
            max_steps=self.max_steps,
            mode=self.mode,
            patrol_steps=self.patrol_steps,
            targets=self.targets,
            message_loss=self.message_loss,
            comm_delay=self.comm_delay,
        )

    def robot_params(self, wmap: WorldMap | None = None) -> RobotParams:
        """What every robot of the run is told; without `wmap` the parameters must be
        resolved (side filled in from the map)."""
        side = wmap.side if wmap is not None else self.side
        if not side > 0:
            raise MapError("robot parameters need the grid side: resolve the run parameters "
                           "against the map first")
        try:
            return RobotParams(
                side=side,
                consensus_tolerance=self.consensus_tolerance,
                agree_steps=self.agree_steps,
                isolation_steps=self.isolation_steps,
                team_size=self.robots,
                policy=self.policy,
                max_delay=self.comm_delay,
                mode=self.mode,
                targets=self.targets or (len(wmap.targets) if wmap is not None else 0),
            )
        except ValueError as exc:
            raise MapError(str(exc)) from None

    def resolved(self, wmap: WorldMap) -> RunParams:
        """The same parameters with the map's ranges filled in."""
        return replace(self, side=wmap.side, sensing_range=wmap.sensing_range,
                       comm_range=wmap.comm_range, targets=self.targets or len(wmap.targets))

"""Run parameters: one definition behind the CLI options, the ROS parameters and the YAML
parameter files, so every path builds the same world and the same robots from them."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from trigrid_agent import policy as policies
from trigrid_agent.robot import RobotParams

from .mapfile import MapError, WorldMap, check_enough_vertices, load
from .world import WorldConfig


@dataclass(frozen=True)
class RunParams:
    map: str = "paper_like"          # embedded map name or YAML path
    robots: int = 3
    seed: int = 0
    policy: str = "paper"
    side: float = 0.0                # 0: take it from the map
    sensing_range: float = 0.0       # 0: take it from the map
    comm_range: float = 0.0          # 0: take it from the map
    frames: str = "private"
    max_steps: int = 20000
    consensus_tolerance: float = 1e-6
    agree_steps: int = 3
    isolation_steps: int = 10
    message_loss: float = 0.0
    comm_delay: int = 0

    def __post_init__(self) -> None:
        # Checked here, not only when robots are built, so that a world node started with an
        # unknown policy refuses at once instead of waiting for robots that would refuse.
        try:
            policies.check(self.policy)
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
        check_enough_vertices(wmap)
        return wmap

    def world_config(self) -> WorldConfig:
        return WorldConfig(
            robots=self.robots,
            seed=self.seed,
            frames=self.frames,
            max_steps=self.max_steps,
            message_loss=self.message_loss,
            comm_delay=self.comm_delay,
        )

    def robot_params(self, wmap: WorldMap) -> RobotParams:
        try:
            return RobotParams(
                side=wmap.side,
                consensus_tolerance=self.consensus_tolerance,
                agree_steps=self.agree_steps,
                isolation_steps=self.isolation_steps,
                team_size=self.robots,
                policy=self.policy,
                max_delay=self.comm_delay,
            )
        except ValueError as exc:
            raise MapError(str(exc)) from None

    def resolved(self, wmap: WorldMap) -> RunParams:
        """The same parameters with the map's ranges filled in."""
        return replace(self, side=wmap.side, sensing_range=wmap.sensing_range,
                       comm_range=wmap.comm_range)

"""Environments are data: a named preset or a TOML/JSON file with the same fields."""

from __future__ import annotations

import dataclasses
import json
import os
import tomllib
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Environment:
    """What the parents set up: floor, lighting, noise, start pose (target/obstacles later)."""

    name: str = "empty"
    floor_seed: int = 1
    sensor_noise: float = 2.0  # grey-level standard deviation of per-pixel noise
    lighting_drift: float = 0.0  # relative amplitude of a slow (20 s) gain oscillation
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    target: str = "none"  # none | still | circle
    target_start: tuple[float, float] = (0.45, 0.0)
    target_radius: float = 0.06
    target_speed: float = 0.03

    def target_spec(self):
        """The ball of this environment, or None."""
        if self.target == "none":
            return None
        from roboinfant.world_sim.target import TargetSpec
        return TargetSpec(radius=self.target_radius, motion=self.target,
                          speed=self.target_speed)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.sensor_noise < 0 or self.sensor_noise > 50:
            raise ValueError(f"environment {self.name}: sensor_noise {self.sensor_noise} "
                             "outside [0, 50]")
        if not 0 <= self.lighting_drift < 1:
            raise ValueError(f"environment {self.name}: lighting_drift outside [0, 1)")
        if len(self.start_pose) != 3:
            raise ValueError(f"environment {self.name}: start_pose needs x, y, theta")
        if self.target not in ("none", "still", "circle"):
            raise ValueError(f"environment {self.name}: target must be none, still or circle")
        if not 0.01 <= self.target_radius <= 0.5:
            raise ValueError(f"environment {self.name}: target_radius outside [0.01, 0.5] m")


PRESETS: dict[str, Environment] = {
    "empty": Environment(name="empty"),
    "empty-clean": Environment(name="empty-clean", sensor_noise=0.0),
    "empty-drift": Environment(name="empty-drift", lighting_drift=0.1),
    "target": Environment(name="target", target="still"),
    "moving-target": Environment(name="moving-target", target="circle"),
}


def from_dict(data: dict[str, Any]) -> Environment:
    """An Environment from a mapping; unknown keys are an error."""
    known = {f.name for f in dataclasses.fields(Environment)}
    unknown = set(data) - known
    if unknown:
        raise ValueError(f"unknown environment fields: {', '.join(sorted(unknown))}")
    for key in ("start_pose", "target_start"):
        if key in data:
            data = {**data, key: tuple(float(v) for v in data[key])}
    env = Environment(**data)
    env.validate()
    return env


def load(name_or_path: str) -> Environment:
    """A preset by name, or an environment file (.toml or .json)."""
    if name_or_path in PRESETS:
        return PRESETS[name_or_path]
    if not os.path.isfile(name_or_path):
        raise ValueError(f"no environment preset or file {name_or_path!r}; "
                         f"presets: {', '.join(PRESETS)}")
    with open(name_or_path, "rb") as fh:
        try:
            data = (tomllib.load(fh) if name_or_path.endswith(".toml")
                    else json.loads(fh.read()))
        except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ValueError(f"environment file {name_or_path}: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"environment file {name_or_path}: not a table")
    data.setdefault("name", os.path.splitext(os.path.basename(name_or_path))[0])
    return from_dict(data)

"""Environments are data: a named preset or a TOML/JSON file with the same fields."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tomllib
from dataclasses import dataclass
from typing import Any

import numpy as np

from roboinfant.world_sim.body import Body
from roboinfant.world_sim.physics import MOTIONS, ROBOT_RADIUS, path_positions

LAYOUTS = ("fixed", "youth", "clutter", "passing")
MAX_OBSTACLES = 32
FLOOR_EXTENT = 1000.0  # m: every position on the floor within +-this of the origin
MAX_HEADING = 100.0  # rad: a start heading beyond this is no heading anyone meant
SWEEP_DT, SWEEP_PERIODS, SWEEP_MAX_S = 0.05, 4, 600.0  # how moving paths are checked, s


@dataclass(frozen=True)
class Obstacle:
    """An upright cylinder standing on the floor, still or moving (see physics.path_positions)."""

    x: float
    y: float
    radius: float = 0.06  # m
    height: float = 0.25  # m
    motion: str = "still"  # still | circle | shuttle
    speed: float = 0.05  # m/s along its path
    path_radius: float = 0.12  # m

    def validate(self, where: str) -> None:
        """Raise ValueError naming the bad field."""
        if not all(math.isfinite(v) for v in (self.x, self.y, self.radius, self.height,
                                               self.speed, self.path_radius)):
            raise ValueError(f"{where}: every number must be finite")
        if not 0.02 <= self.radius <= 0.3:
            raise ValueError(f"{where}: radius {self.radius} outside [0.02, 0.3] m")
        if not 0.1 <= self.height <= 0.4:
            raise ValueError(f"{where}: height {self.height} outside [0.1, 0.4] m")
        if self.motion not in MOTIONS:
            raise ValueError(f"{where}: motion must be one of {', '.join(MOTIONS)}")
        if not 0 <= self.speed <= 0.5 or not 0.01 <= self.path_radius <= 1.0:
            raise ValueError(f"{where}: speed must be in [0, 0.5] m/s and path_radius in "
                             "[0.01, 1] m")


@dataclass(frozen=True)
class Environment:
    """What the parents set up: floor, lighting, noise, start pose, the ball, the obstacles.

    ``layout`` ``fixed`` uses ``obstacles`` as listed; ``youth``, ``passing`` and ``clutter``
    draw a new layout of obstacles (and, for youth and passing, the ball) from each episode's
    seed (world_sim.layouts).
    """

    name: str = "empty"
    floor_seed: int = 1
    sensor_noise: float = 2.0  # grey-level standard deviation of per-pixel noise
    lighting_drift: float = 0.0  # relative amplitude of a slow (20 s) gain oscillation
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    target: str = "none"  # none | still | circle
    target_start: tuple[float, float] = (0.45, 0.0)
    target_radius: float = 0.06
    target_speed: float = 0.03
    obstacles: tuple[Obstacle, ...] = ()
    layout: str = "fixed"  # fixed | youth | passing | clutter
    obstacle_motion: str = "still"  # drawn layouts: how their obstacles move
    body: Body = Body()  # the robot world_sim renders and moves ([body]: world_sim alone)

    def target_spec(self):
        """The ball of this environment, or None."""
        if self.target == "none":
            return None
        from roboinfant.world_sim.ball import TargetSpec
        return TargetSpec(radius=self.target_radius, motion=self.target,
                          speed=self.target_speed)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        self.body.validate(f"environment {self.name}")
        if not 0 <= self.sensor_noise <= 50:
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
        if not 0 <= self.target_speed <= 0.5:
            raise ValueError(f"environment {self.name}: target_speed outside [0, 0.5] m/s")
        if not 0 <= self.floor_seed < 2**32:
            raise ValueError(f"environment {self.name}: floor_seed outside [0, 2**32)")
        if self.layout not in LAYOUTS:
            raise ValueError(f"environment {self.name}: layout must be one of {', '.join(LAYOUTS)}")
        if self.obstacle_motion not in MOTIONS:
            raise ValueError(f"environment {self.name}: obstacle_motion must be one of "
                             f"{', '.join(MOTIONS)}")
        ball = self.target_start if self.target != "none" else None
        spec = self.target_spec()
        check_layout(self.name, self.obstacles, self.start_pose, ball, self.target_radius,
                     None if spec is None else (spec.motion, spec.speed, spec.path_radius))


def _paths(things: list[tuple[float, float, str, float, float]]) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """Times (T,) and centres (K, T, 2) of (x, y, motion, speed, path_radius) things over a few
    periods of the slowest moving one (physics.path_positions)."""
    periods = [2 * math.pi * r / v for _x, _y, m, v, r in things if m != "still" and v > 0]
    t = np.arange(0.0, min(SWEEP_PERIODS * max(periods, default=0.0), SWEEP_MAX_S), SWEEP_DT)
    return t, np.stack([path_positions(np.array([x, y]), MOTIONS.index(m), v, r, t)
                        for x, y, m, v, r in things])


def check_layout(name: str, obstacles: tuple[Obstacle, ...], start: tuple[float, ...],
                 ball: tuple[float, ...] | None, ball_radius: float,
                 ball_path: tuple[str, float, float] | None = None) -> None:
    """Raise ValueError on an impossible layout: a bad obstacle, the robot's start inside one
    (at t = 0), two obstacles overlapping or the ball inside one, at t = 0 or anywhere on their
    paths when they move (``ball_path``: the ball's motion, speed and path radius). A moving
    obstacle may run into the robot: that is a collision, not an impossible room."""
    places = [("the robot's start", start[:2])] + [(f"obstacle {i}", (o.x, o.y))
                                                    for i, o in enumerate(obstacles)]
    if ball is not None:
        places.append(("the ball", ball[:2]))
    for what, (x, y) in places:
        if not (abs(x) <= FLOOR_EXTENT and abs(y) <= FLOOR_EXTENT):
            raise ValueError(f"environment {name}: {what} at ({x:g}, {y:g}) is off the floor "
                             f"(|x|, |y| <= {FLOOR_EXTENT:g} m)")
    if len(start) > 2 and not abs(start[2]) <= MAX_HEADING:
        raise ValueError(f"environment {name}: the robot's heading {start[2]:g} rad is beyond "
                         f"+-{MAX_HEADING:g}")
    if len(obstacles) > MAX_OBSTACLES:
        raise ValueError(f"environment {name}: {len(obstacles)} obstacles, at most "
                         f"{MAX_OBSTACLES}")
    for i, ob in enumerate(obstacles):
        ob.validate(f"environment {name}: obstacle {i}")
    for i, a in enumerate(obstacles):
        for j in range(i + 1, len(obstacles)):
            b = obstacles[j]
            if math.hypot(a.x - b.x, a.y - b.y) < a.radius + b.radius:
                raise ValueError(f"environment {name}: obstacles {i} and {j} overlap")
        if math.hypot(a.x - start[0], a.y - start[1]) < a.radius + ROBOT_RADIUS:
            raise ValueError(f"environment {name}: the robot's start ({start[0]:g}, "
                             f"{start[1]:g}) is inside obstacle {i} (robot radius "
                             f"{ROBOT_RADIUS} m)")
        if ball is not None and math.hypot(a.x - ball[0], a.y - ball[1]) < a.radius + ball_radius:
            raise ValueError(f"environment {name}: the ball at ({ball[0]:g}, {ball[1]:g}) is "
                             f"inside obstacle {i}")
    things = [(o.x, o.y, o.motion, o.speed, o.path_radius) for o in obstacles]
    radii = [o.radius for o in obstacles]
    if ball is not None:
        things.append((ball[0], ball[1], *(ball_path or ("still", 0.0, 0.1))))
        radii.append(ball_radius)
    if not any(m != "still" and v > 0 for _x, _y, m, v, _r in things):
        return
    t, xy = _paths(things)
    for i in range(len(obstacles)):
        for j in range(i + 1, len(things)):
            gap = np.hypot(*(xy[i] - xy[j]).T) - radii[i] - radii[j]
            if (gap < 0).any():
                what = (f"the ball and obstacle {i}" if j == len(obstacles)
                        else f"obstacles {i} and {j}")
                raise ValueError(f"environment {name}: {what} run into each other on their "
                                 f"paths (at t = {t[int(np.argmax(gap < 0))]:.1f} s)")


PRESETS: dict[str, Environment] = {
    "empty": Environment(name="empty"),
    "empty-clean": Environment(name="empty-clean", sensor_noise=0.0),
    "empty-drift": Environment(name="empty-drift", lighting_drift=0.1),
    "target": Environment(name="target", target="still"),
    "moving-target": Environment(name="moving-target", target="circle"),
    "obstacles": Environment(name="obstacles", layout="clutter"),
    "obstacles-fixed": Environment(name="obstacles-fixed", obstacles=(
        Obstacle(0.55, 0.05, 0.06, 0.3), Obstacle(0.75, -0.35, 0.08, 0.2),
        Obstacle(0.9, 0.4, 0.05, 0.4), Obstacle(0.3, -0.45, 0.05, 0.15))),
    "youth": Environment(name="youth", target="still", layout="youth"),
    "youth-passing": Environment(name="youth-passing", target="still", layout="passing"),
    "youth-moving": Environment(name="youth-moving", target="still", layout="youth",
                                obstacle_motion="shuttle"),
}


def _shown(value: Any) -> str:
    """A value as an error shows it: its repr, cut short."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _typed(where: str, name: str, kind: str, value: Any) -> Any:
    """One field's value from a file, of its field's kind (a bool is not a number, a number is
    not a string); ValueError naming the field."""
    if kind in ("float", "int"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}{name} must be a number, not {_shown(value)}")
        if kind == "int" and isinstance(value, int):
            return value
        try:
            number = float(value)
        except OverflowError:  # an integer beyond any float
            number = math.inf
        if not math.isfinite(number):
            raise ValueError(f"{where}{name} must be finite, not {_shown(value)}")
        if kind == "int" and not number.is_integer():
            raise ValueError(f"{where}{name} must be a whole number, not {_shown(value)}")
        return int(number) if kind == "int" else number
    if kind == "str":
        if not isinstance(value, str):
            raise ValueError(f"{where}{name} must be a string, not {_shown(value)}")
        return value
    n = kind.count("float")  # tuple[float, float(, float)]: a position (and a heading)
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ValueError(f"{where}{name} must be a list of {n} numbers, not {_shown(value)}")
    return tuple(_typed(where, f"{name}[{i}]", "float", v) for i, v in enumerate(value))


def _fields(cls: type, row: dict[str, Any], where: str) -> dict[str, Any]:
    """A table's fields for ``cls``, each of its field's kind; unknown ones refused."""
    kinds = {f.name: str(f.type) for f in dataclasses.fields(cls)}
    unknown = set(row) - set(kinds)
    if unknown:
        raise ValueError(f"{where}unknown fields {', '.join(sorted(unknown))}")
    return {k: v if k in ("obstacles", "body") else _typed(where, k, kinds[k], v)
            for k, v in row.items()}


def from_dict(data: dict[str, Any]) -> Environment:
    """An Environment from a mapping: every field of its kind, unknown keys an error."""
    known = {f.name for f in dataclasses.fields(Environment)}
    unknown = set(data) - known
    if unknown:
        raise ValueError(f"unknown environment fields: {', '.join(sorted(unknown))}")
    name = data.get("name", "?")
    try:
        data = _fields(Environment, data, "")
        if "obstacles" in data:
            rows = data["obstacles"]
            if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
                raise ValueError("obstacles must be a list of tables ([[obstacles]] in TOML)")
            obs = []
            for i, row in enumerate(rows):
                if "x" not in row or "y" not in row:
                    raise ValueError(f"obstacle {i}: needs x and y")
                obs.append(Obstacle(**_fields(Obstacle, row, f"obstacle {i}: ")))
            data = {**data, "obstacles": tuple(obs)}
        if "body" in data:
            if not isinstance(data["body"], dict):
                raise ValueError("body must be a table ([body] in TOML)")
            data = {**data, "body": Body(**_fields(Body, data["body"], "body."))}
        env = Environment(**data)
    except (TypeError, ValueError) as exc:
        text = str(exc)
        if not text.startswith("environment"):
            text = f"environment {name}: {text}"
        raise ValueError(text) from None
    env.validate()
    return env


def load(name_or_path: str) -> Environment:
    """A preset by name, or an environment file (.toml or .json)."""
    if name_or_path in PRESETS:
        return PRESETS[name_or_path]
    if not os.path.isfile(name_or_path):
        raise ValueError(f"no environment preset or file {name_or_path!r}; "
                         f"presets: {', '.join(PRESETS)}")
    data = _read(name_or_path, "environment")
    data.setdefault("name", os.path.splitext(os.path.basename(name_or_path))[0])
    return from_dict(data)


def _read(path: str, what: str) -> dict[str, Any]:
    """The table of a .toml (or .json) file; ValueError ``"{what} file {path}: ..."``."""
    with open(path, "rb") as fh:
        try:
            data = tomllib.load(fh) if path.endswith(".toml") else json.loads(fh.read())
        except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ValueError(f"{what} file {path}: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{what} file {path}: not a table")
    return data


def body_of(path: str) -> Body:
    """The ``[body]`` table of a file (an environment file's, or a file of it alone),
    checked; ValueError naming the file and what is wrong."""
    if not os.path.isfile(path):
        raise ValueError(f"body file {path}: no such file")
    table = _read(path, "body").get("body")
    if not isinstance(table, dict):
        raise ValueError(f"body file {path}: no [body] table")
    try:
        body = Body(**_fields(Body, table, "body."))
        body.validate(f"body file {path}")
    except (TypeError, ValueError) as exc:
        text = str(exc)
        raise ValueError(text if text.startswith("body file") else f"body file {path}: {text}"
                         ) from None
    return body


def _toml(value: Any) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def to_toml(env: Environment) -> str:
    """An environment as the file ``load`` reads back to it (``[[obstacles]]``, ``[body]``)."""
    lines, tables = [], []
    for f in dataclasses.fields(Environment):
        value = getattr(env, f.name)
        if f.name == "obstacles":
            for ob in value:
                tables.append("[[obstacles]]\n" + "".join(
                    f"{g.name} = {_toml(getattr(ob, g.name))}\n"
                    for g in dataclasses.fields(Obstacle)))
        elif f.name == "body":
            tables.append("[body]\n" + "".join(f"{g.name} = {_toml(getattr(value, g.name))}\n"
                                                for g in dataclasses.fields(Body)))
        else:
            lines.append(f"{f.name} = {_toml(value)}")
    return "\n".join(lines) + "\n\n" + "\n".join(tables)

"""The parents arrange the room: each episode's ball and obstacles, drawn from its seed.

``youth`` (§5): the ball ahead, 0.6–0.8 m away and wholly in the camera's view (the body's
camera: ``ball_in_view``), with one obstacle standing in the straight path
to it (offset sideways so the ball stays in view at the start, but not far enough for the robot's
footprint to pass) and one or two more beside or behind the ball. ``passing`` (as the paper's
Fig. 13): the ball 0.6–0.8 m ahead and one obstacle on the way to it, with room to pass on
either side. ``clutter`` (§4.3): four to six obstacles around the robot and no ball.
``fixed``: the environment's own list. Every drawn layout passes ``envs.check_layout``. Pure:
a seed in, a layout out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from roboinfant.world_sim.envs import Environment, Obstacle, check_layout
from roboinfant.world_sim.physics import ROBOT_RADIUS, ball_image

BALL_DISTANCE = (0.6, 0.8)  # youth: robot to ball, m
BALL_BEARING = 0.3  # youth: rad either side of straight ahead
BLOCKER_FRACTION = (0.5, 0.62)  # youth: the blocker's place along the line to the ball
BLOCKER_OFFSET = (0.09, 0.17)  # youth: the blocker's centre sideways of that line, m
# the parents' grades of youth rooms (as LEM grades starts): the blocker's offset sideways of the
# line to the ball, m, from clear of the robot's path to the youth rooms' own and straight on it
GRADE_OFFSETS = ((0.30, 0.40), (0.22, 0.30), (0.17, 0.22), BLOCKER_OFFSET, (0.0, 0.09))


@dataclass(frozen=True)
class Layout:
    """One episode's room: the robot's start, the ball (None: no ball) and the obstacles."""

    start: tuple[float, float, float]
    ball: tuple[float, float] | None
    obstacles: tuple[Obstacle, ...]


def ball_in_view(env: Environment, ball: tuple[float, float]) -> bool:
    """Whether the whole ball stands in the image of the environment's camera (its body's)
    from the start: where the operator can point at it (§4.2.1). The parents draw every room
    so, on every body: a steeper or narrower camera than today's sees less far."""
    _u, _v, _d, seen = ball_image(env.body.camera(), np.zeros((1, 3)),
                                  np.array([ball], float), env.target_radius)
    return bool(seen[0])


def _acceptable(env: Environment, obs: tuple[Obstacle, ...], ball: tuple[float, float]
                ) -> bool:
    """Whether a drawn room is one the parents keep: possible (``envs.check_layout``) and its
    ball wholly in view at the start (``ball_in_view``)."""
    spec = env.target_spec()
    try:
        check_layout(env.name, obs, (0.0, 0.0), ball, env.target_radius,
                     None if spec is None else (spec.motion, spec.speed, spec.path_radius))
    except ValueError:
        return False
    return ball_in_view(env, ball)


def _clear(obs: list[Obstacle], cand: Obstacle, gap: float = 0.05) -> bool:
    return all(math.hypot(o.x - cand.x, o.y - cand.y) >= o.radius + cand.radius + gap
               for o in obs)


def _moving(env: Environment, rng: np.random.Generator, ob: Obstacle) -> Obstacle:
    if env.obstacle_motion == "still":
        return ob
    return replace(ob, motion=env.obstacle_motion, speed=float(rng.uniform(0.03, 0.06)),
                   path_radius=float(rng.uniform(0.06, 0.12)))


def _youth(env: Environment, rng: np.random.Generator,
           offset: tuple[float, float] = BLOCKER_OFFSET) -> Layout:
    while True:
        d = float(rng.uniform(*BALL_DISTANCE))
        b = float(rng.uniform(-BALL_BEARING, BALL_BEARING))
        ball = (d * math.cos(b), d * math.sin(b))
        # the blocker: part way along the line, offset sideways less than the footprint clears
        r = float(rng.uniform(0.04, 0.07))
        f = float(rng.uniform(*BLOCKER_FRACTION))
        off = float(rng.choice([-1, 1]) * rng.uniform(*offset))
        px, py = f * ball[0] - off * math.sin(b), f * ball[1] + off * math.cos(b)
        obs = [_moving(env, rng, Obstacle(px, py, r, float(rng.uniform(0.1, 0.4))))]
        for _ in range(int(rng.integers(1, 3))):  # beside or behind the ball
            for _try in range(20):
                dd = d + float(rng.uniform(-0.1, 0.35))
                bb = b + float(rng.uniform(-0.9, 0.9))
                cand = Obstacle(dd * math.cos(bb), dd * math.sin(bb),
                                float(rng.uniform(0.04, 0.08)), float(rng.uniform(0.1, 0.4)))
                far_from_ball = math.hypot(cand.x - ball[0], cand.y - ball[1]) > (
                    cand.radius + 0.3)
                if far_from_ball and math.hypot(cand.x, cand.y) > ROBOT_RADIUS + 0.25 and _clear(
                        obs, cand):
                    obs.append(_moving(env, rng, cand))
                    break
        if math.hypot(px, py) - r - ROBOT_RADIUS < 0.08:
            continue
        if _acceptable(env, tuple(obs), ball):
            return Layout((0.0, 0.0, 0.0), ball, tuple(obs))


def _passing(env: Environment, rng: np.random.Generator) -> Layout:
    while True:
        d = float(rng.uniform(*BALL_DISTANCE))
        b = float(rng.uniform(-0.2, 0.2))
        ball = (d * math.cos(b), d * math.sin(b))
        r = float(rng.uniform(0.04, 0.07))
        f = float(rng.uniform(0.45, 0.6))
        # beside the line by just enough for the ball to show past it at the start, never
        # enough for the footprint to pass straight
        seen = (math.asin(r / (f * d)) + math.asin(env.target_radius / d)) * f * d + 0.04
        off = float(rng.choice([-1, 1]) * rng.uniform(seen, seen + 0.04))
        px, py = f * ball[0] - off * math.sin(b), f * ball[1] + off * math.cos(b)
        ob = _moving(env, rng, Obstacle(px, py, r, float(rng.uniform(0.1, 0.4))))
        if math.hypot(px, py) - r - ROBOT_RADIUS < 0.1:
            continue
        if _acceptable(env, (ob,), ball):
            return Layout((0.0, 0.0, 0.0), ball, (ob,))


def _clutter(env: Environment, rng: np.random.Generator) -> Layout:
    obs: list[Obstacle] = []
    want = int(rng.integers(4, 7))
    while len(obs) < want:
        d = float(rng.uniform(ROBOT_RADIUS + 0.2, 1.2))
        b = float(rng.uniform(-1.2, 1.2))
        cand = Obstacle(d * math.cos(b), d * math.sin(b), float(rng.uniform(0.04, 0.1)),
                        float(rng.uniform(0.1, 0.4)))
        if _clear(obs, cand, 0.1):
            moved = _moving(env, rng, cand)
            try:  # moving obstacles must not run into each other on their paths
                check_layout(env.name, (*obs, moved), (0.0, 0.0), None, 0.0)
            except ValueError:
                continue
            obs.append(moved)
    return Layout((0.0, 0.0, 0.0), None, tuple(obs))


def graded(env: Environment, seed: int, grade: int) -> Layout:
    """A youth room of the parents' ``grade`` (0..len(GRADE_OFFSETS)-1): as ``env``'s youth
    rooms, the blocker offset from the line to the ball by that grade's ``GRADE_OFFSETS``."""
    if not 0 <= grade < len(GRADE_OFFSETS):
        raise ValueError(f"grade must be in 0..{len(GRADE_OFFSETS) - 1}, not {grade}")
    return _youth(env, np.random.default_rng([seed, 0x6AD, grade]), GRADE_OFFSETS[grade])


def draw(env: Environment, seed: int) -> Layout:
    """The layout of one episode of ``env`` for ``seed`` (the same seed, the same room)."""
    if env.layout == "fixed":
        ball = env.target_start if env.target != "none" else None
        return Layout(tuple(env.start_pose), ball, env.obstacles)
    rng = np.random.default_rng([seed, 0x1A70])
    if env.layout == "passing":
        return _passing(env, rng)
    return _youth(env, rng) if env.layout == "youth" else _clutter(env, rng)

"""A planner that knows the room: how solvable the youth rooms are for this robot (evaluation's
yardstick only; no behaviour may read what it reads).

At each decision it tries every plan "one of the 25 actions for ``FIRST`` frames, then one of
``THEN`` for ``LATER`` frames" on a copy of the geometric world's true state (poses, wheels,
obstacles and ball), and takes the first action of the plan that ends nearest the ball without
coming closer than ``MARGIN`` to an obstacle's surface (a plan that touches the ball wins).
Receding horizon, so it is greedy: a success rate below 1 says the room is hard even for a
robot that sees everything, within the episode's frames.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roboinfant.actions import N_ACTIONS, STOP_ACTION
from roboinfant.actions import index as action_index
from roboinfant.world_sim import physics
from roboinfant.world_sim.geometric import GeometricWorld

FIRST, LATER = 8, 16  # frames of a plan's two parts
THEN = tuple(action_index(r, l) for r, l in ((0, 0), (0, 2), (2, 0), (0, 1), (1, 0)))
MARGIN = 0.02  # m of clearance a plan keeps from every obstacle's surface
_ARRAYS = ("pose", "wheels", "t", "target_start", "obs_start", "obs_r", "obs_h", "obs_motion",
           "obs_speed", "obs_path", "obs_active", "colliding", "collisions")


def _costs(world: GeometricWorld, plans: np.ndarray) -> np.ndarray:
    """(E, P) costs of P plans (P, 2) = (first action, then action) from every robot's true
    state, all in one geometric world of E * P robots: the final distance to the ball, plus 10
    (and more the deeper) if a plan came within MARGIN of an obstacle, minus 5 if it touched
    the ball."""
    n, p = world.n, len(plans)
    trial = dataclasses.replace(world, n=n * p)
    for name in _ARRAYS:
        setattr(trial, name, np.repeat(getattr(world, name), p, axis=0))
    first, then = np.tile(plans[:, 0], n), np.tile(plans[:, 1], n)
    near = np.zeros(n * p)
    hit = np.zeros(n * p, bool)
    for frame in range(FIRST + LATER):
        trial.step(first if frame < FIRST else then)
        hit |= trial.touching()
        oxy = trial.obstacle_xy()
        gap = np.hypot(oxy[..., 0] - trial.pose[:, None, 0], oxy[..., 1]
                       - trial.pose[:, None, 1]) - trial.obs_r - physics.ROBOT_RADIUS
        gap = np.where(trial.obs_active, gap, np.inf).min(axis=1)
        near = np.maximum(near, np.where(gap < MARGIN, 1.0 + 50.0 * (MARGIN - gap), 0.0))
    ball = trial.target_xy()
    dist = np.hypot(ball[:, 0] - trial.pose[:, 0], ball[:, 1] - trial.pose[:, 1])
    return (dist + 10.0 * near - 5.0 * hit).reshape(n, p)


def run(world: GeometricWorld, max_steps: int, frames_per_action: int = 4
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run every placed room until contact or ``max_steps`` frames; (success, collided, frames)
    per room, as ``youth.run`` counts them."""
    n = world.n
    success, collided = np.zeros(n, bool), np.zeros(n, bool)
    steps, done = np.zeros(n, int), np.zeros(n, bool)
    while not done.all():
        plans = np.array([(a, b) for a in range(N_ACTIONS) for b in THEN])
        costs = _costs(world, plans)
        choice = plans[costs.argmin(axis=1), 0]  # the first of equal costs, as trying in order
        for _ in range(frames_per_action):
            live = ~done & ~success & (steps < max_steps)
            onset = world.step(np.where(live, choice, STOP_ACTION))
            collided |= onset & live
            steps += live
            success |= world.touching() & live
        done |= success | (steps >= max_steps)
    return success, collided, steps

"""A planner that knows the room: how solvable the youth rooms are for this robot (evaluation's
yardstick only; no behaviour may read what it reads).

At each decision it tries every plan "one of the 25 actions for ``FIRST`` frames, then one of
``THEN`` for ``LATER`` frames" on a copy of the geometric world's true state (poses, wheels,
obstacles and ball), and takes the first action of the plan that ends nearest the ball, by the
grid distance round the obstacles (a wavefront over the room from the ball, the footprint kept
clear of every obstacle's start), without coming closer than ``MARGIN`` to an obstacle's
surface (a plan that touches the ball wins). A straight-line distance would leave it stuck
behind the blocker. A success rate below 1 says the room is hard even for a robot that sees
everything, within the episode's frames.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roboinfant.science.actions import N_ACTIONS, STOP_ACTION
from roboinfant.science.actions import index as action_index
from roboinfant.world_sim import physics
from roboinfant.world_sim.geometric import GeometricWorld

FIRST, LATER = 8, 16  # frames of a plan's two parts
THEN = tuple(action_index(r, l) for r, l in ((0, 0), (0, 2), (2, 0), (0, 1), (1, 0)))
MARGIN = 0.005  # m of clearance a plan keeps from every obstacle's surface (the grid keeps more)
CELL = 0.02  # m, the distance grid's cells
LOOKAHEAD = 10  # cells down the field to the waypoint a plan aims at
CLEAR = 0.05  # m the grid keeps beyond the footprint (more than MARGIN, so its paths are kept)
WALL = 6.0  # a step inside that clearance costs this many times its length
EXTENT = (-1.5, 2.5, -2.0, 2.0)  # m, x0, x1, y0, y1 of the distance grid round the start
_ARRAYS = ("pose", "wheels", "t", "target_start", "obs_start", "obs_r", "obs_h", "obs_motion",
           "obs_speed", "obs_path", "obs_active", "colliding", "collisions")


def _costs(world: GeometricWorld, plans: np.ndarray, fields: list[np.ndarray]) -> np.ndarray:
    """(E, P) costs of P plans (P, 2) = (first action, then action) from every robot's true
    state, all in one geometric world of E * P robots: the final grid distance to the ball
    (``fields``, one per robot), plus 10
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
    rooms = np.repeat(np.arange(n), p)
    xy = trial.pose[:, :2]
    # the way round: to a waypoint LOOKAHEAD cells down the field from where the robot is
    # (a plan too short to gain distance round an obstacle still gains on the waypoint)
    way = np.repeat(waypoints(fields, world.pose[:, :2]), p, axis=0)
    to_way = np.hypot(*(xy - way).T)
    dist = grid_distance(fields, rooms, xy)
    return (to_way + 0.2 * dist + 10.0 * near - 5.0 * hit).reshape(n, p)


def waypoints(fields: list[np.ndarray], xy: np.ndarray) -> np.ndarray:
    """(E, 2) for each robot the point LOOKAHEAD cells along the field's steepest descent from
    its cell (the grid's shortest way round the obstacles to the ball)."""
    x0, _, y0, _ = EXTENT
    out = np.empty((len(xy), 2))
    for e, (f, (x, y)) in enumerate(zip(fields, xy, strict=True)):
        i = int(np.clip((y - y0) / CELL, 0, f.shape[0] - 1))
        j = int(np.clip((x - x0) / CELL, 0, f.shape[1] - 1))
        for _ in range(LOOKAHEAD):
            best = (f[i, j], i, j)
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    ii, jj = i + di, j + dj
                    if 0 <= ii < f.shape[0] and 0 <= jj < f.shape[1] and f[ii, jj] < best[0]:
                        best = (f[ii, jj], ii, jj)
            if best[1:] == (i, j):
                break
            i, j = best[1:]
        out[e] = (x0 + (j + 0.5) * CELL, y0 + (i + 0.5) * CELL)
    return out


def distance_field(ball: np.ndarray, obs_xy: np.ndarray, obs_r: np.ndarray,
                   active: np.ndarray) -> np.ndarray:
    """(rows, cols) the grid distance, m, from every cell of EXTENT to the ball round the
    obstacles, by a wavefront: a step into a cell where the footprint would come within CLEAR
    of an obstacle costs WALL times its length, so the way round is taken and a robot pressed
    against an obstacle still reads the way out."""
    x0, x1, y0, y1 = EXTENT
    xs = np.arange(x0, x1, CELL) + CELL / 2
    ys = np.arange(y0, y1, CELL) + CELL / 2
    gx, gy = np.meshgrid(xs, ys)
    wall = np.zeros(gx.shape, bool)
    for (ox, oy), r, on in zip(obs_xy, obs_r, active, strict=True):
        if on:
            wall |= np.hypot(gx - ox, gy - oy) < r + physics.ROBOT_RADIUS + CLEAR
    weight = np.where(wall, WALL, 1.0)
    to_ball = np.hypot(gx - ball[0], gy - ball[1])
    d = np.where(to_ball < physics.ROBOT_RADIUS + 0.02, to_ball, np.inf)
    h, w = d.shape
    steps = [(dy, dx, CELL * float(np.hypot(dx, dy))) for dy in (-1, 0, 1) for dx in (-1, 0, 1)
             if dx or dy]
    for _ in range(6 * max(h, w)):
        new = d.copy()
        for dy, dx, length in steps:  # reach each cell from its neighbour (dy, dx) away
            src = d[max(dy, 0):h + min(dy, 0), max(dx, 0):w + min(dx, 0)]
            dst = (slice(max(-dy, 0), h + min(-dy, 0)), slice(max(-dx, 0), w + min(-dx, 0)))
            new[dst] = np.minimum(new[dst], src + length * weight[dst])
        if np.array_equal(new, d):
            break
        d = new
    return d


def grid_distance(fields: list[np.ndarray], rooms: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """The grid distance to the ball at points xy (k, 2) of rooms (k,): the nearest reachable
    cell's value."""
    x0, _, y0, _ = EXTENT
    col = np.clip(((xy[:, 0] - x0) / CELL).astype(int), 0, fields[0].shape[1] - 1)
    row = np.clip(((xy[:, 1] - y0) / CELL).astype(int), 0, fields[0].shape[0] - 1)
    out = np.array([fields[r][i, j] for r, i, j in zip(rooms, row, col, strict=True)])
    return np.where(np.isfinite(out), out, 50.0)  # off the grid


def run(world: GeometricWorld, max_steps: int, frames_per_action: int = 4
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run every placed room until contact or ``max_steps`` frames; (success, collided, frames)
    per room, as ``youth.run`` counts them."""
    n = world.n
    success, collided = np.zeros(n, bool), np.zeros(n, bool)
    steps, done = np.zeros(n, int), np.zeros(n, bool)
    ball, oxy = world.target_xy(), world.obstacle_xy()
    fields = [distance_field(ball[i], oxy[i], world.obs_r[i], world.obs_active[i])
              for i in range(n)]
    while not done.all():
        plans = np.array([(a, b) for a in range(N_ACTIONS) for b in THEN])
        costs = _costs(world, plans, fields)
        choice = plans[costs.argmin(axis=1), 0]  # the first of equal costs, as trying in order
        for _ in range(frames_per_action):
            live = ~done & ~success & (steps < max_steps)
            onset = world.step(np.where(live, choice, STOP_ACTION))
            collided |= onset & live
            steps += live
            success |= world.touching() & live
        done |= success | (steps >= max_steps)
    return success, collided, steps

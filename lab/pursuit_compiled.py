"""Pursuit training (§4, eq. (6), LEM) on the geometric open floor, compiled: ``pursuit.train``'s
decisions between two evaluations in one numba call, and each evaluation's episodes in another.

Each decision does what ``pursuit.train`` does step by step in Python, in the same order and
with the same random draws from the same generators (numba's ``np.random.Generator`` methods
give numpy's streams): epsilon-greedy choice, the action held ``frames_per_action`` frames
(``physics.drive``), the ball's image (``physics._point_image``, ``_disc``), the state
(§4.2.2), eq. (6), the LEM schedule, and new in-view starts for the episodes that ended. The
Q table, the visit counts and the curve are the same bit for bit
(``tests/unit/learner/test_pursuit.py``). Pure, but for ``forget_stale_kernels`` (numba's cache).
"""

from __future__ import annotations

import hashlib
import math
import os
import sys
from collections import deque
from collections.abc import Callable

import numba as nb
import numpy as np

from roboinfant.learner import pursuit
from roboinfant.learner.pursuit import (
    PursuitConfig,
    Tracker,
    _greedy_row,
    _q_update,
    _situation,
)
from roboinfant.science import actions, curriculum
from roboinfant.science.actions import N_ACTIONS, STOP_ACTION
from roboinfant.science.curriculum import LemSchedule
from roboinfant.world_sim import physics
from roboinfant.world_sim.geometric import GeometricWorld

# The settings a compiled chunk reads, in this order, as one float array.
_SETTINGS = ("epsilon", "epsilon_min", "epsilon_decay_steps", "alpha", "alpha_min",
             "alpha_decay_steps", "gamma", "max_steps", "frames_per_action", "width",
             "size_small", "size_large", "move_px", "grow_px", "in_view")
# The world's, after them (``_settings``): focal, cx, cy, height_m, forward, tilt, img_w, img_h,
# radius_r, radius_l, wheel_base, gain, dt, ball_radius, motion, speed, path_radius, noise_px.


def suited(cfg: PursuitConfig, world: object, make_world: Callable[[int], object]) -> bool:
    """Whether training in ``world`` (from ``make_world``, which also makes the worlds that try
    the starts) can run compiled: geometric worlds alike, no obstacle in any slot, the ball
    still or circling, at least one LEM level and a success window of at least one episode,
    and ``cfg.compiled``."""
    if (not cfg.compiled or type(world) is not GeometricWorld or cfg.lem_window < 1
            or cfg.lem_levels < 1):
        return False
    probe = make_world(1)
    if type(probe) is not GeometricWorld:
        return False
    same = (world.camera, world.params, world.target, world.dt) == (
        probe.camera, probe.params, probe.target, probe.dt)
    return (same and not world.obs_active.any() and world.target.motion in ("still", "circle")
            and world.wheel_table.shape == (N_ACTIONS, 2))


def _settings(cfg: PursuitConfig, world: GeometricWorld) -> np.ndarray:
    cam, p, ball = world.camera, world.params, world.target
    values = [float(getattr(cfg, k)) for k in _SETTINGS] + [
        cam.focal, (cam.width - 1) / 2, (cam.height - 1) / 2, cam.height_m, cam.forward,
        cam.tilt, cam.width, cam.height, p.radius_r, p.radius_l, p.wheel_base,
        physics.lag_gain(p, world.dt), world.dt, ball.radius, ball.motion_code, ball.speed,
        ball.path_radius, world.noise_px]
    return np.array(values, float)


@nb.njit(cache=True)
def _linear(start: float, end: float, steps: float, t: int) -> float:
    return end + (start - end) * max(0.0, 1.0 - t / max(steps, 1.0))


@nb.njit(cache=True)
def _ball_at(sx: float, sy: float, t: float, motion: float, speed: float, path_radius: float
             ) -> tuple[float, float]:
    if motion != 1.0:  # still
        return sx, sy
    r = max(path_radius, 1e-9)
    phase = speed / r * t
    return sx - r + r * math.cos(phase), sy + r * math.sin(phase)


@nb.njit(cache=True)
def _sees(w: np.ndarray, px: float, py: float, th: float, bx: float, by: float
          ) -> tuple[float, float, bool]:
    """(x, diameter, wholly in view) of the ball at bx, by from pose px, py, th."""
    u, v, z = physics._point_image(px, py, math.cos(th), math.sin(th), bx, by, w[13], w[0],
                                   w[1], w[2], w[3], w[4], math.sin(w[5]), math.cos(w[5]))
    u, v, d, visible = physics._disc(u, v, z, w[13], w[0], int(w[6]), int(w[7]))
    return u, d, visible


@nb.njit(cache=True)
def _observe(w: np.ndarray, pose, t, start, wrng, found, x, size) -> None:
    n = len(t)
    for i in range(n):
        bx, by = _ball_at(start[i, 0], start[i, 1], t[i], w[14], w[15], w[16])
        x[i], size[i], found[i] = _sees(w, pose[i, 0], pose[i, 1], pose[i, 2], bx, by)
    if w[17] > 0:  # the tracker-like noise, drawn for every robot as ``observe`` draws it
        x += wrng.normal(0, w[17], n)
        size += wrng.normal(0, w[17], n)
    for i in range(n):
        if not found[i]:
            x[i], size[i] = 0.0, 0.0


@nb.njit(cache=True)
def _remember(c: np.ndarray, i: int, found, x, size, prev_found, prev_x, prev_size, last_x,
              prev_action) -> int:
    """Robot i's state from this observation, then its memory of it (``Tracker.state``)."""
    sit = _situation(found[i], x[i], size[i], prev_found[i], prev_x[i], prev_size[i], last_x[i],
                     c[9], c[10], c[11], c[12], c[13])
    prev_found[i], prev_x[i], prev_size[i] = found[i], x[i], size[i]
    if found[i]:
        last_x[i] = x[i]
    return sit * N_ACTIONS + prev_action[i]


@nb.njit(cache=True)
def _record(lem: np.ndarray, recent: np.ndarray, success: bool, levels: int, advance: float
            ) -> None:
    """``LemSchedule.record``: lem = [level, oldest slot, episodes held, successes held]."""
    window = len(recent)
    if lem[2] == window:  # full: the oldest leaves
        lem[3] -= recent[lem[1]]
        recent[lem[1]] = success
        lem[1] = (lem[1] + 1) % window
    else:
        recent[(lem[1] + lem[2]) % window] = success
        lem[2] += 1
    lem[3] += 1 if success else 0
    if lem[0] < levels - 1 and lem[2] == window and lem[3] / window >= advance:
        lem[0] += 1
        lem[1], lem[2], lem[3] = 0, 0, 0


@nb.njit(cache=True)
def _starts(rng, w: np.ndarray, m: int, ranges: np.ndarray, in_view: bool
            ) -> tuple[np.ndarray, np.ndarray]:
    """``pursuit.in_view_starts``: m starts in ``ranges`` (closest, farthest, widest bearing:
    the level's ``curriculum.start_ranges``), redrawn until the ball is in view."""
    lo, hi, b = ranges[0], ranges[1], ranges[2]
    d_out, b_out = np.zeros(m), np.zeros(m)
    todo = np.arange(m)
    while len(todo):
        dd, bb = rng.uniform(lo, hi, len(todo)), rng.uniform(-b, b, len(todo))
        keep = np.zeros(len(todo), np.bool_)
        for j in range(len(todo)):
            bx, by = _ball_at(dd[j] * math.cos(bb[j]), dd[j] * math.sin(bb[j]), 0.0, w[14],
                              w[15], w[16])
            keep[j] = _sees(w, 0.0, 0.0, 0.0, bx, by)[2] or not in_view
            if keep[j]:
                d_out[todo[j]], b_out[todo[j]] = dd[j], bb[j]
        todo = todo[~keep]
    return d_out, b_out


@nb.njit(cache=True)
def chunk(q, count, s, ep_len, pose, wheels, t, start, prev_found, prev_x, prev_size, last_x,
          prev_action, rng, wrng, lem, recent, table, c, w, ranges: np.ndarray,
          advance: float, step: int, until: int) -> int:
    """``pursuit.train``'s decisions from ``step`` until ``until`` frames, every array updated
    in place; the frame count reached. ``ranges`` (levels, 3): each LEM level's starts."""
    levels = len(ranges)
    n, frames = len(s), int(c[8])
    a = np.empty(n, np.int64)
    commands = np.empty((n, 2))
    balls = np.empty((n, frames, 2))
    active = np.ones(n, np.bool_)
    found, x, size = np.zeros(n, np.bool_), np.zeros(n), np.zeros(n)
    s2 = np.empty(n, np.int64)
    stop = table[STOP_ACTION].copy()
    while step < until:
        eps = _linear(c[0], c[1], c[2], step)
        alpha = _linear(c[3], c[4], c[5], step)
        explore = rng.random(n)
        wild = rng.integers(0, N_ACTIONS, n)
        noise = rng.random((n, N_ACTIONS))
        for i in range(n):
            a[i] = wild[i] if explore[i] < eps else _greedy_row(q[s[i]], noise[i])
            commands[i, 0], commands[i, 1] = table[a[i], 0], table[a[i], 1]
            now = t[i]
            for f in range(frames):  # summed frame by frame, as ``step`` does
                now = now + w[12]
                balls[i, f, 0], balls[i, f, 1] = _ball_at(start[i, 0], start[i, 1], now,
                                                          w[14], w[15], w[16])
            t[i] = now
        hit, taken = physics.drive(pose, wheels, commands, active, balls, w[13], w[11], w[8],
                                   w[9], w[10], w[12], stop)
        prev_action[:] = a
        ep_len += taken
        _observe(w, pose, t, start, wrng, found, x, size)
        for i in range(n):
            s2[i] = _remember(c, i, found, x, size, prev_found, prev_x, prev_size, last_x,
                              prev_action)
        _q_update(q, s, a, hit.astype(np.float64), s2, hit, alpha, c[6])
        for i in range(n):
            count[s[i], a[i]] += 1
        s[:] = s2
        ended = np.flatnonzero(hit | (ep_len >= c[7]))
        for i in ended:
            _record(lem, recent, hit[i], levels, advance)
        if len(ended):
            d, b = _starts(rng, w, len(ended), ranges[lem[0]], c[14] != 0)
            for j in range(len(ended)):  # ``GeometricWorld.reset`` and ``Tracker.reset``
                i = ended[j]
                pose[i, :], wheels[i, :], t[i] = 0.0, 0.0, 0.0
                start[i, 0], start[i, 1] = d[j] * math.cos(b[j]), d[j] * math.sin(b[j])
                prev_found[i], last_x[i], prev_action[i] = False, c[9] / 2, STOP_ACTION
                ep_len[i] = 0
            _observe(w, pose, t, start, wrng, found, x, size)
            for i in ended:
                s[i] = _remember(c, i, found, x, size, prev_found, prev_x, prev_size, last_x,
                                 prev_action)
        step += taken.sum()
    return step


@nb.njit(cache=True)
def episodes(q, pose, wheels, t, start, prev_found, prev_x, prev_size, last_x, prev_action,
             rng, wrng, table, c, w) -> tuple[np.ndarray, np.ndarray]:
    """``pursuit.run_episodes`` of the greedy policy, ties broken by ``rng``: every world from
    its start until contact or ``max_steps`` frames; (success, frames) per world."""
    n, frames = len(t), int(c[8])
    success, steps, done = np.zeros(n, np.bool_), np.zeros(n, np.int64), np.zeros(n, np.bool_)
    a = np.empty(n, np.int64)
    commands = np.empty((n, 2))
    balls = np.empty((n, frames, 2))
    found, x, size = np.zeros(n, np.bool_), np.zeros(n), np.zeros(n)
    stop = table[STOP_ACTION].copy()
    while not done.all():
        _observe(w, pose, t, start, wrng, found, x, size)
        noise = rng.random((n, N_ACTIONS))
        for i in range(n):
            s = _remember(c, i, found, x, size, prev_found, prev_x, prev_size, last_x,
                          prev_action)
            a[i] = _greedy_row(q[s], noise[i])
            commands[i, 0], commands[i, 1] = table[a[i], 0], table[a[i], 1]
            now = t[i]
            for f in range(frames):
                now = now + w[12]
                balls[i, f, 0], balls[i, f, 1] = _ball_at(start[i, 0], start[i, 1], now,
                                                          w[14], w[15], w[16])
            t[i] = now
        hit, taken = physics.drive(pose, wheels, commands, ~done, balls, w[13], w[11], w[8],
                                   w[9], w[10], w[12], stop)
        prev_action[:] = a
        steps += taken
        success |= hit & (steps <= c[7])
        done |= hit | (steps >= c[7])
    return success, steps


_BUILDS_ON = (physics, pursuit, curriculum, actions)  # modules whose code the kernels hold


_FRESH: list[bool] = []  # the check below has run in this process


def forget_stale_kernels(stamp_dir: str | None = None) -> bool:
    """Drop this module's cached kernels when a module they build on (physics, pursuit,
    curriculum, actions) changed since they were compiled: numba's cache checks a kernel's own
    file only, and would go on running the old code of a changed ``physics._point_image``.
    True when they were dropped (they compile again on their first call). The digest of those
    modules is kept in ``stamp_dir`` (default: numba's cache folder of this module)."""
    kernels = [f for f in vars(sys.modules[__name__]).values()
               if isinstance(f, nb.core.registry.CPUDispatcher)]
    digest = hashlib.sha256()
    for mod in _BUILDS_ON:
        with open(mod.__file__, "rb") as fh:
            digest.update(fh.read())
    stamp = os.path.join(stamp_dir or chunk._cache.cache_path, "pursuit_compiled.deps")
    try:
        with open(stamp) as fh:
            if fh.read() == digest.hexdigest():
                return False
    except OSError:
        pass
    for f in kernels:
        f._cache.flush()
    try:
        with open(stamp, "w") as fh:
            fh.write(digest.hexdigest())
    except OSError:  # a read-only checkout: compiled again next time too
        pass
    return True


class Trainer:
    """The compiled chunk bound to one training's world, memory, generator and schedule."""

    def __init__(self, cfg: PursuitConfig, world: GeometricWorld, trk: Tracker,
                 rng: np.random.Generator, sched: LemSchedule) -> None:
        self.cfg, self.world, self.trk, self.rng, self.sched = cfg, world, trk, rng, sched
        if not _FRESH:  # once a process: its kernels load from the cache on their first call
            forget_stale_kernels()
            _FRESH.append(True)
        values = _settings(cfg, world)
        self.c, self.w = values[:len(_SETTINGS)], values[len(_SETTINGS):]
        self.table = np.ascontiguousarray(world.wheel_table, float)
        ranges = [curriculum.start_ranges(k, cfg.lem_levels, cfg.task_distance,
                                          cfg.task_bearing) for k in range(cfg.lem_levels)]
        self.ranges = np.array([(lo, hi, b) for (lo, hi), b in ranges], float)

    def evaluate(self, q: np.ndarray, make_world: Callable[[int], object],
                 distances: np.ndarray, bearings: np.ndarray, seed: int
                 ) -> tuple[np.ndarray, np.ndarray]:
        """``pursuit.run_episodes`` of ``q``'s greedy policy (ties by a generator seeded
        ``seed``), compiled; (success, frames to contact) per start."""
        n = len(distances)
        wd = make_world(n)
        wd.reset(np.arange(n), distances, bearings)
        trk = Tracker(n, self.cfg.width)
        return episodes(q, wd.pose, wd.wheels, wd.t, wd.target_start, trk.prev_found,
                        trk.prev_x, trk.prev_size, trk.last_x,
                        np.ascontiguousarray(trk.prev_action, np.int64),
                        np.random.default_rng(seed), wd.rng, self.table, self.c, self.w)

    def run(self, q: np.ndarray, count: np.ndarray, s: np.ndarray, ep_len: np.ndarray,
            step: int, until: int) -> int:
        """Train from frame ``step`` until ``until``, as ``pursuit.train``'s loop would; the
        frame count reached. The world, the memory and the schedule are left as the loop
        leaves them."""
        wd, trk, sched = self.world, self.trk, self.sched
        window = sched.window
        recent = np.zeros(window, np.int64)
        held = list(sched.recent)
        recent[:len(held)] = held
        lem = np.array([sched.level, 0, len(held), sum(held)], np.int64)
        trk.prev_action = np.ascontiguousarray(trk.prev_action, np.int64)
        step = chunk(q, count, s, ep_len, wd.pose, wd.wheels, wd.t, wd.target_start,
                     trk.prev_found, trk.prev_x, trk.prev_size, trk.last_x, trk.prev_action,
                     self.rng, wd.rng, lem, recent, self.table, self.c, self.w, self.ranges,
                     float(self.cfg.lem_advance), int(step), int(until))
        sched.level = int(lem[0])
        order = [(int(lem[1]) + k) % window for k in range(int(lem[2]))]
        sched.recent = deque(bool(recent[k]) for k in order)
        return int(step)

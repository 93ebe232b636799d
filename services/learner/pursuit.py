"""Childhood (§4): Q-learned target pursuit with Learning from Easy Missions, top to bottom.

State (§4.2.2): 9 target situations (3 positions x 3 sizes) x (9 changes + "just appeared"),
plus 2 lost situations = 92, times the 25 previous actions = 2300 states. Actions: the 25.
Q-learning, eq. (6), gamma = 0.9, reward 1 on touching the target, 0 otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numba as nb
import numpy as np

from roboinfant.learner.settings import PursuitConfig  # noqa: F401 (its home: settings)
from roboinfant.science.actions import (
    CAMERA_WIDTH,
    N_ACTIONS,
    STOP_ACTION,
)
from roboinfant.science.curriculum import draw_starts

N_SITUATIONS = 92
N_STATES = N_SITUATIONS * N_ACTIONS  # 2300
LOST_LEFT, LOST_RIGHT = 90, 91


# -- the state (§4.2.2) ------------------------------------------------------------------------
@nb.njit(cache=True)
def _situation(found: bool, x: float, size: float, prev_found: bool, prev_x: float,
               prev_size: float, last_x: float, width: float, small: float, large: float,
               move_px: float, grow_px: float) -> int:
    if not found:
        return LOST_LEFT if last_x < width / 2 else LOST_RIGHT
    third = x * 3 // width
    pos = min(max(int(third), 0), 2) if math.isfinite(third) else 0  # as numpy's cast
    sz = 0 if size < small else 2 if size > large else 1
    dx, ds = x - prev_x, size - prev_size
    move = 0 if dx < -move_px else 2 if dx > move_px else 1
    grow = 0 if ds > grow_px else 2 if ds < -grow_px else 1
    return (pos * 3 + sz) * 10 + (move * 3 + grow if prev_found else 9)


@nb.njit(cache=True)
def _situations(found, x, size, prev_found, prev_x, prev_size, last_x, width: float,
                small: float, large: float, move_px: float, grow_px: float) -> np.ndarray:
    out = np.empty(len(found), np.int64)
    for i in range(len(found)):
        out[i] = _situation(found[i], x[i], size[i], prev_found[i], prev_x[i], prev_size[i],
                            last_x[i], width, small, large, move_px, grow_px)
    return out


def situation(cfg: PursuitConfig, found: np.ndarray, x: np.ndarray, size: np.ndarray,
              prev_found: np.ndarray, prev_x: np.ndarray, prev_size: np.ndarray,
              last_x: np.ndarray) -> np.ndarray:
    """The 92 visual situations (§4.2.2): (position thirds, size) x (change or just
    appeared), or lost to the left or right (compiled; arrays of one robot or many)."""
    f = lambda a, dt=float: np.ascontiguousarray(a, dt)  # noqa: E731
    return _situations(f(found, bool), f(x), f(size), f(prev_found, bool), f(prev_x),
                       f(prev_size), f(last_x), float(cfg.width), float(cfg.size_small),
                       float(cfg.size_large), float(cfg.move_px), float(cfg.grow_px))


def state_index(sit: np.ndarray, prev_action: np.ndarray) -> np.ndarray:
    """State = situation x previous action (0 .. 2299)."""
    return sit * N_ACTIONS + prev_action


@dataclass
class Tracker:
    """Per-robot memory the state needs: the previous observation and where it was last seen."""

    n: int
    width: int = CAMERA_WIDTH
    prev_found: np.ndarray = field(init=False)
    prev_x: np.ndarray = field(init=False)
    prev_size: np.ndarray = field(init=False)
    last_x: np.ndarray = field(init=False)
    prev_action: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.prev_found = np.zeros(self.n, bool)
        self.prev_x = np.zeros(self.n)
        self.prev_size = np.zeros(self.n)
        self.last_x = np.full(self.n, self.width / 2)
        self.prev_action = np.full(self.n, STOP_ACTION, int)

    def reset(self, idx: np.ndarray) -> None:
        """Forget robots ``idx`` (new episode)."""
        self.prev_found[idx] = False
        self.last_x[idx] = self.width / 2
        self.prev_action[idx] = STOP_ACTION

    def state(self, cfg: PursuitConfig, found, x, size,
              only: np.ndarray | None = None) -> np.ndarray:
        """State indices for this observation; then remember it (for robots ``only``, if
        given: the others' memory is left as it was)."""
        sit = situation(cfg, found, x, size, self.prev_found, self.prev_x, self.prev_size,
                        self.last_x)
        s = state_index(sit, self.prev_action)
        sel = slice(None) if only is None else only
        self.prev_found[sel], self.prev_x[sel], self.prev_size[sel] = found[sel], x[sel], size[sel]
        self.last_x[sel] = np.where(found, x, self.last_x)[sel]
        return s


# -- Q-learning (eq. (6)) ------------------------------------------------------------------------
# Evaluation's tie-break: one fixed pseudo-random order of the actions per state, the same in
# every process, so that a greedy policy acts alike in one process and on the bus.
_TIES = np.random.default_rng(0x7E5).random((N_STATES, N_ACTIONS)) + 1e-9


@nb.njit(cache=True)
def _greedy_row(row: np.ndarray, noise: np.ndarray) -> int:
    best, pick, top = row.max(), 0, -1.0
    for a in range(len(row)):
        if row[a] == best and noise[a] > top:
            pick, top = a, noise[a]
    return pick


@nb.njit(cache=True)
def _greedy(q: np.ndarray, states: np.ndarray, noise: np.ndarray) -> np.ndarray:
    out = np.empty(len(states), np.int64)
    for i in range(len(states)):
        out[i] = _greedy_row(q[states[i]], noise[i])
    return out


def greedy(q: np.ndarray, states: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
    """argmax_a Q(s, a), ties broken at random with ``rng``, or, with None, by the state's
    fixed order (deterministic: evaluation)."""
    states = np.asarray(states, np.int64)
    noise = _TIES[states] if rng is None else rng.random((len(states), q.shape[1]))
    return _greedy(q, states, noise)


@nb.njit(cache=True)
def _q_update(q, s, a, r, s2, terminal, alpha: float, gamma: float) -> None:
    target = np.empty(len(s))
    for i in range(len(s)):  # every target from the table before this batch's updates
        target[i] = r[i] + (0.0 if terminal[i] else gamma * q[s2[i]].max())
    for i in range(len(s)):  # then one update after another, as one-step Q-learning
        q[s[i], a[i]] = (1 - alpha) * q[s[i], a[i]] + alpha * target[i]


def q_update(q: np.ndarray, s: np.ndarray, a: np.ndarray, r: np.ndarray, s2: np.ndarray,
             terminal: np.ndarray, alpha: float, gamma: float) -> None:
    """Eq. (6): Q(s,a) <- (1 - alpha) Q(s,a) + alpha (r + gamma max_a' Q(s',a'))."""
    i64 = lambda v: np.ascontiguousarray(v, np.int64)  # noqa: E731
    _q_update(q, i64(s), i64(a), np.ascontiguousarray(r, float), i64(s2),
              np.ascontiguousarray(terminal, bool), float(alpha), float(gamma))


def warm_up() -> None:
    """Load the compiled kernels (situations, greedy choice, eq. (6)) once, so that a service's
    first decision is as quick as the others (the first call of each loads or compiles it)."""
    one, zero = np.ones(1, bool), np.zeros(1)
    situation(PursuitConfig(), one, zero, zero, one, zero, zero, zero)
    q = np.zeros((N_STATES, N_ACTIONS))
    s = np.zeros(1, np.int64)
    greedy(q, s, None)
    greedy(q, s, np.random.default_rng(0))
    q_update(q, s, s, zero, s, one, 0.1, 0.9)


def linear(start: float, end: float, steps: int, t: int) -> float:
    """Linear schedule from ``start`` to ``end`` over ``steps``."""
    return end + (start - end) * max(0.0, 1.0 - t / max(steps, 1))


# -- training and evaluation ---------------------------------------------------------------------
@dataclass
class Curve:
    """A learning curve: environment steps and greedy success on hard starts."""

    steps: list[int] = field(default_factory=list)
    success: list[float] = field(default_factory=list)
    levels: list[int] = field(default_factory=list)

    def steps_to(self, rate: float) -> int | None:
        """The first step count at which success reached ``rate``."""
        return next((s for s, v in zip(self.steps, self.success, strict=True) if v >= rate),
                    None)


def hold(world, actions: np.ndarray, frames: int, active: np.ndarray) -> tuple[np.ndarray,
                                                                            np.ndarray]:
    """Step every world ``frames`` times with ``actions`` (stopped once touching); (touched,
    frames taken) per robot. A world with its own ``hold`` (the geometric world on an open
    floor: one compiled call) does it itself."""
    fast = getattr(world, "hold", None)
    done = fast(actions, frames, active) if fast is not None else None
    if done is not None:
        return done
    touched = np.zeros(len(actions), bool)
    taken = np.zeros(len(actions), int)
    for _ in range(frames):
        world.step(np.where(touched | ~active, STOP_ACTION, actions))
        taken += ~touched & active
        touched |= world.touching() & active
    return touched, taken


def in_view_starts(cfg: PursuitConfig, make_world: Callable[[int], object],
                   rng: np.random.Generator, n: int, level: int,
                   probes: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Start (distance, bearing) pairs of a level of the task, where the target is wholly in
    view unless ``cfg.in_view`` is off. ``probes`` keeps the worlds that try the starts, by
    size, for the next call (a world is reset before each try, so reusing one changes nothing)."""
    d = np.zeros(n)
    b = np.zeros(n)
    todo = np.arange(n)
    probes = {} if probes is None else probes
    probe = probes.get(n)
    if probe is None:
        probe = probes[n] = make_world(n)
    while len(todo):
        dd, bb = draw_starts(rng, len(todo), level, cfg.lem_levels, cfg.task_distance,
                             cfg.task_bearing)
        probe.reset(todo, dd, bb)
        ok = probe.observe().found[todo] | (not cfg.in_view)
        d[todo[ok]], b[todo[ok]] = dd[ok], bb[ok]
        todo = todo[~ok]
    return d, b


def run_episodes(cfg: PursuitConfig, make_world: Callable[[int], object],
                 policy: Callable[[np.ndarray, np.random.Generator], np.ndarray],
                 distances: np.ndarray, bearings: np.ndarray, seed: int,
                 progress: Callable[[int], None] | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Run one episode per start in parallel; (success, frames to contact) per start
    (``progress`` hears how many have ended, after each decision)."""
    n = len(distances)
    world = make_world(n)
    world.reset(np.arange(n), distances, bearings)
    trk = Tracker(n, cfg.width)
    rng = np.random.default_rng(seed)
    success = np.zeros(n, bool)
    steps = np.zeros(n, int)
    done = np.zeros(n, bool)
    while not done.all():
        obs = world.observe()
        a = policy(trk.state(cfg, obs.found, obs.x, obs.size), rng)
        hit, taken = hold(world, a, cfg.frames_per_action, ~done)
        trk.prev_action = a
        steps += taken
        success |= hit & (steps <= cfg.max_steps)
        done |= hit | (steps >= cfg.max_steps)
        if progress is not None:
            progress(int(done.sum()))
    return success, steps

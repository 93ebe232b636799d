"""Pursuit's training (§4, eq. (6), LEM) on the geometric worlds: tabular Q-learning over many
worlds at once, its learning curve, and the compiled loop where it applies
(``pursuit_compiled``). The learner's own core (states, the greedy choice, the update) is
``learner.pursuit``."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from roboinfant.lab import pursuit_compiled
from roboinfant.learner.pursuit import (
    N_STATES,
    Curve,
    PursuitConfig,
    Tracker,
    greedy,
    hold,
    in_view_starts,
    linear,
    q_update,
    run_episodes,
)
from roboinfant.science.actions import N_ACTIONS
from roboinfant.science.curriculum import LemSchedule


def train(cfg: PursuitConfig, make_world: Callable[[int], object],
          progress: Callable[[int, float, int], None] | None = None,
          visits: np.ndarray | None = None) -> tuple[np.ndarray, Curve]:
    """Tabular Q-learning over ``cfg.envs`` geometric worlds (one decision per
    ``frames_per_action`` frames); the Q table and the learning curve (greedy success on a
    fixed set of hard, in-view starts against environment frames). ``visits`` (2300, 25), if
    given, receives how often each Q(s, a) was updated up to the returned table."""
    rng = np.random.default_rng(cfg.seed)
    q = np.zeros((N_STATES, N_ACTIONS))
    count = np.zeros((N_STATES, N_ACTIONS), np.int64)
    n = cfg.envs
    world = make_world(n)
    trk = Tracker(n, cfg.width)
    sched = LemSchedule(cfg.lem_levels, cfg.lem_advance, cfg.lem_window,
                        level=0 if cfg.lem else cfg.lem_levels - 1)
    ev_d, ev_b = in_view_starts(cfg, make_world, np.random.default_rng(cfg.seed + 1),
                                cfg.eval_episodes, cfg.lem_levels - 1)
    curve = Curve()
    fast = None
    if pursuit_compiled.suited(cfg, world, make_world):  # the loops below, compiled
        fast = pursuit_compiled.Trainer(cfg, world, trk, rng, sched)
    best = {"success": -1.0, "q": q.copy(), "count": count.copy()}

    def result() -> np.ndarray:
        if visits is not None:
            visits[...] = best["count"] if cfg.keep_best else count
        return best["q"] if cfg.keep_best else q

    def evaluate(step: int) -> None:
        if fast is not None:
            succ, _ = fast.evaluate(q, make_world, ev_d, ev_b, cfg.seed + 2)
        else:
            succ, _ = run_episodes(cfg, make_world, lambda st, r: greedy(q, st, r), ev_d,
                                   ev_b, cfg.seed + 2)
        curve.steps.append(step)
        curve.success.append(float(succ.mean()))
        curve.levels.append(sched.level)
        if curve.success[-1] >= best["success"]:
            best.update(success=curve.success[-1], q=q.copy(), count=count.copy())
        if progress is not None:
            progress(step, curve.success[-1], sched.level)

    probes: dict = {}

    def reset(idx: np.ndarray) -> None:
        d, b = in_view_starts(cfg, make_world, rng, len(idx), sched.level, probes)
        world.reset(idx, d, b)
        trk.reset(idx)

    everyone = np.ones(n, bool)
    reset(np.arange(n))
    ep_len = np.zeros(n, int)
    obs = world.observe()
    s = trk.state(cfg, obs.found, obs.x, obs.size)
    step, next_eval = 0, 0
    while step < cfg.total_steps:
        if step >= next_eval:
            evaluate(step)
            next_eval += cfg.eval_every
            if cfg.stop_at and curve.success[-1] >= cfg.stop_at:
                return result(), curve
        if fast is not None:
            step = fast.run(q, count, s, ep_len, step, min(next_eval, cfg.total_steps))
            continue
        eps = linear(cfg.epsilon, cfg.epsilon_min, cfg.epsilon_decay_steps, step)
        alpha = linear(cfg.alpha, cfg.alpha_min, cfg.alpha_decay_steps, step)
        a = np.where(rng.random(n) < eps, rng.integers(0, N_ACTIONS, n), greedy(q, s, rng))
        hit, taken = hold(world, a, cfg.frames_per_action, everyone)
        trk.prev_action = a
        ep_len += taken
        timeout = ep_len >= cfg.max_steps
        obs = world.observe()
        s2 = trk.state(cfg, obs.found, obs.x, obs.size)
        q_update(q, s, a, hit.astype(float), s2, hit, alpha, cfg.gamma)
        np.add.at(count, (s, a), 1)
        s = s2
        ended = np.flatnonzero(hit | timeout)
        for i in ended:
            sched.record(bool(hit[i]))
        if len(ended):
            reset(ended)
            ep_len[ended] = 0
            obs = world.observe()
            s[ended] = trk.state(cfg, obs.found, obs.x, obs.size, only=ended)[ended]
        step += int(taken.sum())
    evaluate(step)
    return result(), curve


def timed_train(cfg: PursuitConfig, make_world, progress=None) -> tuple[np.ndarray, Curve, float]:
    """``train`` and the seconds it took."""
    t0 = time.perf_counter()
    q, curve = train(cfg, make_world, progress)
    return q, curve, time.perf_counter() - t0

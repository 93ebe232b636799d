"""Training the learned detour (``detour_learning``) in youth rooms the parents grade: a batch
of rooms at a time, each batch's clean success deciding whether the next is harder (the
blocker nearer the line to the ball, ``layouts.GRADE_OFFSETS``). The rooms come from the caller
(the geometric world with each robot's obstacle memory); the learner never builds a world."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from roboinfant.learner import youth
from roboinfant.learner.detour_learning import (
    N_STATES,
    DetourLearningConfig,
    SmdpLearner,
    forward_actions,
)
from roboinfant.science.actions import N_ACTIONS

TRAINING_SEEDS = 1_000_000  # training rooms' seeds start here: apart from every evaluation's


@dataclass
class Batch:
    """One training batch: its grade, exploration and outcome."""

    grade: int
    rooms: int
    epsilon: float
    success: float
    collisions: float
    avoid_share: float


def train(make_world: Callable[[list[int], int], object], policy: youth.YouthPolicy,
          cfg: DetourLearningConfig, grades: int,
          progress: Callable[[Batch], None] | None = None) -> tuple[np.ndarray, list[Batch]]:
    """Q-learn the detour (§4.2's learning, §5's coordination) over ``cfg.episodes`` rooms
    from ``make_world(seeds, grade)``; the parents move to the next of ``grades`` when a batch
    succeeds cleanly in ``cfg.promote`` of its rooms. Returns the Q table and each batch."""
    q = np.zeros((N_STATES, N_ACTIONS))
    learner = SmdpLearner(q, cfg.alpha, cfg.gamma, cfg.step_cost, cfg.shaping,
                           forward_actions(policy.geometry))
    grade, done, batches = 0, 0, []
    while done < cfg.episodes:
        n = min(cfg.envs, cfg.episodes - done)
        seeds = list(range(TRAINING_SEEDS + cfg.seed * cfg.episodes + done,
                           TRAINING_SEEDS + cfg.seed * cfg.episodes + done + n))
        eps = cfg.epsilon * (1.0 - 0.9 * done / cfg.episodes)
        out = youth.run(make_world(seeds, grade), policy, "learned", cfg.episode_frames,
                        seed=cfg.seed * 7919 + done, learner=learner, epsilon=eps)
        b = Batch(grade, n, eps, float(out.success.mean()), float(out.collided.mean()),
                  out.avoid_share)
        batches.append(b)
        if progress is not None:
            progress(b)
        if b.success >= cfg.promote and grade < grades - 1:
            grade += 1
        done += n
    return q, batches

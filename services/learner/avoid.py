"""Obstacle avoidance (§4.3(b)): obstacle tracking learned like target pursuit, then avoidance
derived from it through four clusters of the action coefficients (a1, a2) of babyhood.

1. Obstacle tracking is Q-learned "in the same manner as the target pursuit": ``pursuit.train``
   itself, on ``ObstacleTask`` worlds where the observation is the obstacle candidate (box
   centre x, box width) and the reward is touching the obstacle.
2. The 25 actions' (a1, a2) are clustered into four categories (Fig. 12(a)).
3. In a state, the category C^t of the obstacle-tracking action is found, and the avoidance
   action is the one with the smallest obstacle-tracking action value among the other
   categories (ties: the action farthest from the tracking action in the (a1, a2) plane).
   The rule reads learned values only: Q starts at 0 and rewards are positive, so an action
   never tried in a state would otherwise always look the least tracking-like.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from roboinfant.learner.pursuit import N_SITUATIONS, PursuitConfig
from roboinfant.science.actions import N_ACTIONS, OBSTACLE_LARGE_PX, OBSTACLE_SMALL_PX, STOP_ACTION

N_CATEGORIES = 4
MIN_VISITS = 3  # updates before a learned Q(s, a) is read by the avoidance rule


def tracking_config(**kw) -> PursuitConfig:
    """Obstacle tracking's settings: pursuit's, with the obstacle box-width thresholds."""
    base = PursuitConfig(size_small=OBSTACLE_SMALL_PX, size_large=OBSTACLE_LARGE_PX,
                         grow_px=4.0, total_steps=1_500_000)
    return replace(base, **kw)


def kmeans(points: np.ndarray, k: int = N_CATEGORIES, iters: int = 100) -> np.ndarray:
    """Labels (n,) of k-means on points (n, 2), deterministic: farthest-point initialisation
    from the point nearest the origin (the stop action's region)."""
    pts = np.asarray(points, float)
    centres = [pts[np.argmin(np.linalg.norm(pts, axis=1))]]
    while len(centres) < k:
        d = np.min([np.linalg.norm(pts - c, axis=1) for c in centres], axis=0)
        centres.append(pts[int(np.argmax(d))])
    c = np.array(centres)
    labels = np.zeros(len(pts), int)
    for _ in range(iters):
        new = np.linalg.norm(pts[:, None] - c[None], axis=2).argmin(axis=1)
        if np.array_equal(new, labels) and _ > 0:
            break
        labels = new
        c = np.array([pts[labels == j].mean(axis=0) if (labels == j).any() else c[j]
                      for j in range(k)])
    return labels


def categories(coeffs: np.ndarray) -> np.ndarray:
    """The four action categories (Fig. 12(a)): k-means of the actions' (a1, a2)."""
    if coeffs.shape[0] != N_ACTIONS or coeffs.shape[1] < 2:
        raise ValueError(f"coefficients of shape {coeffs.shape}, want ({N_ACTIONS}, >=2)")
    return kmeans(coeffs[:, :2], N_CATEGORIES)


def avoid_action(q_row: np.ndarray, labels: np.ndarray, coeffs: np.ndarray,
                 known: np.ndarray | None = None) -> int:
    """§4.3(b): the action with the smallest obstacle-tracking value Q(s, a) among the
    categories other than C^t, the category of the tracking action argmax_a Q(s, a); ties go
    to the action farthest from the tracking action in the (a1, a2) plane. Only ``known``
    values (learned ones) count: an action never tried in s has no value, not the smallest;
    with fewer than two known categories, the stop action."""
    ok = np.ones(len(q_row), bool) if known is None else np.asarray(known, bool)
    if not ok.any():
        return STOP_ACTION
    track = int(np.flatnonzero(ok)[np.argmax(q_row[ok])])
    others = np.flatnonzero(ok & (labels != labels[track]))
    if not len(others):
        return STOP_ACTION
    low = q_row[others].min()
    tied = others[q_row[others] <= low + 1e-12]
    far = np.linalg.norm(coeffs[tied, :2] - coeffs[track, :2], axis=1)
    return int(tied[int(np.argmax(far))])


def situation_values(q: np.ndarray, visits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per visual situation (92) and action: the visit-weighted mean of Q over the previous
    actions of the state (eq. (6)'s state is situation x previous action), and its visits."""
    qs = q.reshape(N_SITUATIONS, N_ACTIONS, N_ACTIONS)
    vs = visits.reshape(N_SITUATIONS, N_ACTIONS, N_ACTIONS).astype(float)
    n = vs.sum(axis=1)
    return (qs * vs).sum(axis=1) / np.maximum(n, 1.0), n


def avoid_table(q: np.ndarray, labels: np.ndarray, coeffs: np.ndarray,
                visits: np.ndarray | None = None, min_visits: int = MIN_VISITS) -> np.ndarray:
    """The avoidance action of every state (n_states,). With ``visits``, the rule reads only
    values learned from at least ``min_visits`` updates; a state with too few of them reads its
    situation's values instead (the same obstacle position and size, any previous action)."""
    if visits is None:
        return np.array([avoid_action(q[s], labels, coeffs) for s in range(len(q))], int)
    q_sit, n_sit = situation_values(q, visits)
    out = np.empty(len(q), int)
    for s in range(len(q)):
        known = visits[s] >= min_visits
        if len(set(labels[known].tolist())) >= 2:
            out[s] = avoid_action(q[s], labels, coeffs, known)
        else:
            sit = s // N_ACTIONS
            out[s] = avoid_action(q_sit[sit], labels, coeffs, n_sit[sit] >= min_visits)
    return out

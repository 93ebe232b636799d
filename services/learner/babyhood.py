"""Babyhood off-line (§3): averaged pmvfs by least median of squares, the SVD of P (eq. (2)),
principal motions and the action coefficients a_k^i = u_ik s_k (eq. (3)). Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboinfant.science.actions import N_ACTIONS


def lmeds_mean(samples: np.ndarray, candidates: int = 64, seed: int = 0) -> np.ndarray:
    """Least-median-of-squares location of 2-D samples (n, w, 2) per window w, then the mean of
    the inliers (residual within 2.5 robust sigmas) — the paper's outlier-free average [13]."""
    n, w, _ = samples.shape
    if n == 0:
        return np.full((w, 2), np.nan)
    rng = np.random.default_rng(seed)
    idx = rng.choice(n, size=min(candidates, n), replace=False)
    cand = samples[idx]  # (c, w, 2)
    d2 = ((cand[:, None, :, :] - samples[None, :, :, :]) ** 2).sum(-1)  # (c, n, w)
    med = np.median(d2, axis=1)  # (c, w)
    best = med.argmin(axis=0)  # (w,)
    loc = cand[best, np.arange(w)]  # (w, 2)
    sigma2 = (1.4826 * (1 + 5 / max(n - 2, 1))) ** 2 * med[best, np.arange(w)]
    r2 = ((samples - loc[None]) ** 2).sum(-1)  # (n, w)
    inlier = r2 <= 6.25 * np.maximum(sigma2, 0.25)[None]  # (2.5 sigma)^2, sigma >= 0.5 px
    weights = inlier.astype(float)
    return (samples * weights[..., None]).sum(0) / np.maximum(weights.sum(0), 1)[:, None]


def plain_mean(samples: np.ndarray) -> np.ndarray:
    """The plain per-window mean (the comparison for LMedS)."""
    return samples.mean(axis=0) if len(samples) else np.full(samples.shape[1:], np.nan)


@dataclass(frozen=True)
class Pairs:
    """Flow fields (n, rows*cols, 2) with validity, each paired with the action executing."""

    vectors: np.ndarray
    valid: np.ndarray
    actions: np.ndarray
    velocity: np.ndarray  # (n, 2) true v, omega from sim/truth, nan when unknown
    # the frames right after a change of action (the first under the new command, after the old
    # one had settled): their flow, validity, and the old and new actions (what the lag shows)
    changed: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None


def pair_flows(flow_seq: np.ndarray, flows: np.ndarray, valid: np.ndarray,
               wheel_seq: np.ndarray, wheel_action: np.ndarray,
               truth_seq: np.ndarray | None = None, truth_vel: np.ndarray | None = None,
               settle: int = 3) -> Pairs:
    """Pair the flow of frame k (motion from frame k-1 to k) with the action commanded for frame
    k-1, dropping the first ``settle`` frames after each change of action (motor lag); a frame
    commanded twice goes by its last command, as does a frame's true speed."""
    k = np.asarray(flow_seq, np.int64).reshape(-1)
    seqs, acts = _last_of(wheel_seq, np.asarray(wheel_action, np.int64))
    a = _lookup(seqs, acts, k - 1, -2)  # -2: no command for that frame
    keep = a >= 0
    for j in range(1, settle + 1):
        keep &= _lookup(seqs, acts, k - 1 - j, -2) == a
    keep &= np.asarray(valid).reshape(len(k), -1).any(axis=1)
    before = _lookup(seqs, acts, k - 2, -2)
    first = (a >= 0) & (before >= 0) & (before != a)
    for j in range(1, settle + 1):  # the old action had settled: held the frames before
        first &= _lookup(seqs, acts, k - 2 - j, -2) == before
    first &= np.asarray(valid).reshape(len(k), -1).any(axis=1)
    ch = np.flatnonzero(first)
    changed = (flows[ch], valid[ch], before[ch].astype(int), a[ch].astype(int))
    idx = np.flatnonzero(keep)
    vel = np.full((len(idx), 2), np.nan)
    if truth_seq is not None and len(truth_seq):
        tseq, tvel = _last_of(truth_seq, np.asarray(truth_vel, float).reshape(len(truth_seq), 2))
        pos, found = _find(tseq, k[idx])
        vel[found] = tvel[pos[found]]
    return Pairs(vectors=flows[idx], valid=valid[idx], actions=a[idx].astype(int), velocity=vel,
                 changed=changed)


def learn_lag(p: Pairs, model: Sensorimotor, min_change_px: float = 1.0) -> float:
    """The wheels' lag as the share of the way to a new command they go in one frame, from the
    flow of each first frame after a change of action: that flow is the new action's pmvf plus
    (1 - share) of the step from the old one's (a first-order lag, the settling that pairing
    skips). The median over the changes whose pmvfs differ by at least ``min_change_px`` (mean
    per window); nan when there are none."""
    if p.changed is None or not len(p.changed[0]):
        return float("nan")
    vectors, valid, old, new = p.changed
    rest = []
    for f, ok, a0, a1 in zip(vectors, valid, old, new, strict=True):
        d = (model.pmvf[a0] - model.pmvf[a1])[ok]
        if not len(d) or np.linalg.norm(d, axis=1).mean() < min_change_px:
            continue
        e = f[ok].astype(float) - model.pmvf[a1][ok]
        rest.append(float((e * d).sum() / (d * d).sum()))
    return 1.0 - float(np.median(rest)) if rest else float("nan")


def _last_of(seq: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct ``seq`` in order, each with the value that came last for it."""
    seq = np.asarray(seq, np.int64).reshape(-1)
    if len(seq) != len(values):
        raise ValueError(f"{len(seq)} frame numbers for {len(values)} values")
    order = np.argsort(seq, kind="stable")
    s = seq[order]
    last = np.ones(len(s), bool)
    last[:-1] = s[1:] != s[:-1]
    return s[last], values[order][last]


def _find(seqs: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where each of ``k`` is in the sorted ``seqs``, and whether it is there at all."""
    pos = np.minimum(np.searchsorted(seqs, k), max(len(seqs) - 1, 0))
    found = seqs[pos] == k if len(seqs) else np.zeros(len(k), bool)
    return pos, found


def _lookup(seqs: np.ndarray, values: np.ndarray, k: np.ndarray, missing: int) -> np.ndarray:
    """The value of each frame number of ``k`` (``missing`` where it has none)."""
    pos, found = _find(seqs, k)
    return np.where(found, values[pos] if len(seqs) else missing, missing)


@dataclass(frozen=True)
class Sensorimotor:
    """The babyhood model: averaged pmvfs, P, its SVD, principal motions, coefficients."""

    pmvf: np.ndarray  # (25, windows, 2) averaged flow per action
    counts: np.ndarray  # (25,) samples per action
    P: np.ndarray  # (25, 2*windows)
    U: np.ndarray
    S: np.ndarray
    Vt: np.ndarray  # rows: principal motions e_k
    coeffs: np.ndarray  # (25, K) a_k^i = u_ik s_k

    def expected_flow(self, action: int) -> np.ndarray:
        """The averaged pmvf of an action, (windows, 2) — what the floor should do."""
        return self.pmvf[action]

    def top_energy(self, k: int = 2) -> float:
        """Share of the sum of squared singular values in the first k."""
        s2 = self.S ** 2
        return float(s2[:k].sum() / s2.sum()) if s2.sum() > 0 else 0.0


def averaged_pmvfs(p: Pairs, robust: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Per action, the average flow of each window over its valid samples (§3.1)."""
    w = p.vectors.shape[1]
    out = np.zeros((N_ACTIONS, w, 2))
    counts = np.zeros(N_ACTIONS, int)
    for a in range(N_ACTIONS):
        sel = p.actions == a
        counts[a] = int(sel.sum())
        if not counts[a]:
            continue
        v = p.vectors[sel].astype(float)
        ok = p.valid[sel]
        for win in range(w):  # each window averages only its valid samples
            s = v[ok[:, win], win][:, None, :]
            if len(s):
                out[a, win] = (lmeds_mean(s, seed=a * 1000 + win) if robust
                               else plain_mean(s))[0]
    return out, counts


def fit(p: Pairs, k: int = 2, robust: bool = True) -> Sensorimotor:
    """Eq. (2)-(3): P from the averaged pmvfs, P = U S E^T, coefficients a_k^i = u_ik s_k."""
    pmvf, counts = averaged_pmvfs(p, robust)
    if (counts == 0).any():
        missing = np.flatnonzero(counts == 0).tolist()
        raise ValueError(f"no settled flow samples for actions {missing}: record longer")
    P = pmvf.reshape(N_ACTIONS, -1)
    U, S, Vt = np.linalg.svd(P, full_matrices=False)
    return Sensorimotor(pmvf=pmvf, counts=counts, P=P, U=U, S=S, Vt=Vt, coeffs=U[:, :k] * S[:k])


def r2_linear(x: np.ndarray, y: np.ndarray) -> float:
    """R^2 of the least-squares fit y ~ x @ b + c."""
    ok = np.isfinite(y) & np.isfinite(x).all(axis=1)
    x, y = x[ok], y[ok]
    design = np.c_[x, np.ones(len(x))]
    b, *_ = np.linalg.lstsq(design, y, rcond=None)
    res = y - design @ b
    tot = ((y - y.mean()) ** 2).sum()
    return float(1 - (res ** 2).sum() / tot) if tot > 0 else 0.0


def true_speeds(p: Pairs) -> np.ndarray:
    """(25, 2) mean true forward and turning speed of each action (evaluation only)."""
    out = np.full((N_ACTIONS, 2), np.nan)
    for a in range(N_ACTIONS):
        sel = (p.actions == a) & np.isfinite(p.velocity).all(axis=1)
        if sel.any():
            out[a] = p.velocity[sel].mean(axis=0)
    return out


def save(model: Sensorimotor, path: str, centers: np.ndarray, grid_shape: tuple[int, int],
         lag_gain: float = float("nan")) -> None:
    """Write the model file later stages load (``lag_gain``: the wheels' lag babyhood learned,
    ``learn_lag``; nan when it was not)."""
    np.savez(path, pmvf=model.pmvf, counts=model.counts, P=model.P, U=model.U, S=model.S,
             Vt=model.Vt, coeffs=model.coeffs, centers=centers, grid_shape=np.array(grid_shape),
             lag_gain=np.array(lag_gain))

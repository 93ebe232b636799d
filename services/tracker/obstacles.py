"""Obstacle candidates by flow difference (§4.3(a)): the flow observed on a dense grid of
windows against the floor's expected flow p_i of the action in force, learned in babyhood.

The babyhood model holds the averaged pmvf p_i of each action on the 7x7 grid. A quadratic in
image position per action and component (which holds the flow of any plane under small motion)
carries p_i to every window of the denser detection grid. The wheels lag their commands, so
after a change of action the floor's flow moves from the old field towards the new one; the
expected field follows by one blend factor per frame, fitted by least median of squares over the
valid windows. Windows whose flow differs from it by more than a threshold are grouped into
connected regions, the candidates. Pure numpy and OpenCV.
"""

from __future__ import annotations

import os
from collections import deque
from dataclasses import dataclass, field

import cv2
import numba as nb
import numpy as np

from roboinfant.messages import npzfile
from roboinfant.runtime.config import doc
from roboinfant.science.actions import N_ACTIONS, STOP_ACTION
from roboinfant.science.egomotion import FloorGeometry, floor_motion, parallax_points
from roboinfant.science.obstacle_memory import MemoryConfig, ObstacleMemory
from roboinfant.tracker.core import TrackerConfig, compute_flow, flow_at, grid
from roboinfant.tracker.sad import BLOCK


@dataclass
class ObstacleConfig:
    """Obstacle detection settings."""

    rows: int = doc("rows of the detection grid (it contains the 7x7 flow grid)", 13)
    cols: int = doc("columns of the detection grid", 13)
    threshold: float = doc("flow difference from the expected field that flags a window, px",
                           2.0)
    relative: float = doc("the threshold grows by this share of the expected displacement",
                          0.1)
    min_windows: int = doc("fewest flagged windows that make a candidate", 2)
    hold: int = doc("frames a candidate is tracked (by the blocks inside it) once flow "
                    "difference no longer flags it", 30)
    baseline: int = doc("frames between the two images the detection grid is matched on", 6)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if self.threshold <= 0:
            raise ValueError("--obstacle-threshold must be positive")
        if self.min_windows < 1 or self.hold < 0:
            raise ValueError("--min-windows must be >= 1 and --hold >= 0")
        if not 1 <= self.baseline <= 15:
            raise ValueError("--baseline must be in 1..15 frames")
        if self.rows < 2 or self.cols < 2 or self.rows > 64 or self.cols > 64:
            raise ValueError("--obstacle-rows and --obstacle-cols must be in 2..64")


def _quadratic(points: np.ndarray, scale: np.ndarray) -> np.ndarray:
    x = points[:, 0] / scale[0] - 1.0
    y = points[:, 1] / scale[1] - 1.0
    return np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=1)


@dataclass(frozen=True)
class ExpectedFlow:
    """The floor's expected flow of every action at any image point, from the averaged pmvfs."""

    coef: np.ndarray  # (25, 6, 2) quadratic coefficients per action and component
    scale: np.ndarray  # (2,) half the image size (normalised coordinates)

    @classmethod
    def fit(cls, pmvf: np.ndarray, centers: np.ndarray, scale: np.ndarray) -> ExpectedFlow:
        """Least-squares quadratic through each action's averaged pmvf p_i (25, w, 2)."""
        design = _quadratic(centers, scale)
        coef, *_ = np.linalg.lstsq(design, pmvf.transpose(1, 0, 2).reshape(len(centers), -1),
                                   rcond=None)
        return cls(coef=coef.reshape(6, N_ACTIONS, 2).transpose(1, 0, 2), scale=scale)

    def at(self, points: np.ndarray) -> np.ndarray:
        """(25, n, 2) expected flow of every action at points (n, 2)."""
        return np.einsum("nk,akc->anc", _quadratic(points, self.scale), self.coef)


def check_model(path: str) -> ExpectedFlow:
    """The model as the tracker with its default grid and the camera's size would load it;
    ValueError naming the file (callers check it before any process starts)."""
    from roboinfant.science.actions import CAMERA_HEIGHT, CAMERA_WIDTH
    from roboinfant.tracker.core import TrackerConfig, empty_flow
    size = (CAMERA_HEIGHT, CAMERA_WIDTH)
    return load_model(path, empty_flow(TrackerConfig(), *size).centers, size)


def load_model(path: str, flow_centers: np.ndarray, image_size: tuple[int, int]
               ) -> ExpectedFlow:
    """The expected flow from a babyhood model file (``babyhood fit``); ValueError naming the
    file when it is missing, is not a model, or was fitted on another flow grid."""
    if not os.path.isfile(path):
        raise ValueError(f"model {path}: no such file (make one with `roboinfant babyhood fit`)")
    try:
        z = npzfile.read_arrays(path, ("pmvf", "centers"), "sensorimotor model")
    except ValueError as exc:
        raise ValueError(f"model {exc}") from None
    pmvf, centers = z["pmvf"].astype(float), z["centers"].astype(float)
    want = flow_centers.reshape(-1, 2)
    if pmvf.shape != (N_ACTIONS, len(want), 2) or not np.isfinite(pmvf).all():
        raise ValueError(f"model {path}: pmvf of shape {pmvf.shape}, the tracker's flow grid "
                         f"wants ({N_ACTIONS}, {len(want)}, 2)")
    centers = centers.reshape(-1, 2)
    if centers.shape != want.shape or np.abs(centers - want).max() > 0.51:
        raise ValueError(f"model {path}: fitted on another flow grid (window centres differ "
                         "from the tracker's); fit it from a recording of this tracker")
    h, w = image_size
    return ExpectedFlow.fit(pmvf, centers, np.array([w / 2, h / 2]))


@dataclass(frozen=True)
class Candidates:
    """One frame's obstacle candidates and the windows that made them."""

    boxes: np.ndarray  # (n, 4) x, y, w, h
    scores: np.ndarray  # (n,) mean flow difference, px
    flagged: np.ndarray  # (windows,) in a candidate: flow differs from the expected field
    memory: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))
    # (m, 4) the remembered obstacles: floor centre x, y (camera heights), radius, age (frames)
    base: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))
    # (n,) the image row where each candidate meets the floor (-1: not measured this frame)
    motion: np.ndarray = field(default_factory=lambda: np.zeros(2, np.float32))


MUS = np.linspace(0.0, 1.0, 21)  # the blends tried
MUS.flags.writeable = False


def blend(observed: np.ndarray, valid: np.ndarray, old: np.ndarray, new: np.ndarray) -> float:
    """The blend mu in [0, 1] for which old + mu (new - old) fits the observed flow best, by
    least median of squares over the valid windows (the wheels' lag, seen in the image)."""
    if not valid.any():
        return 1.0
    return float(MUS[_least_median(np.ascontiguousarray(observed, np.float64),
                                   np.ascontiguousarray(valid, np.bool_),
                                   np.ascontiguousarray(old, np.float64),
                                   np.ascontiguousarray(new, np.float64), MUS)])


@nb.njit(cache=True)
def _least_median(observed: np.ndarray, valid: np.ndarray, old: np.ndarray, new: np.ndarray,
                  mus: np.ndarray) -> int:
    """The index of the blend whose squared residuals over the valid windows have the least
    median: numpy's ``np.median(r2, axis=1).argmin()`` with the same operations in the same
    order (a NaN median is the first chosen, as argmin chooses it), compiled."""
    idx = np.flatnonzero(valid)
    n = len(idx)
    r2 = np.empty(n)
    best, best_k = np.inf, -1
    for k in range(len(mus)):
        mu = mus[k]
        for j in range(n):
            w = idx[j]
            d0 = (old[w, 0] + mu * (new[w, 0] - old[w, 0])) - observed[w, 0]
            d1 = (old[w, 1] + mu * (new[w, 1] - old[w, 1])) - observed[w, 1]
            r2[j] = d0 * d0 + d1 * d1
        if np.isnan(r2).any():
            return k
        srt = np.sort(r2)
        med = srt[n // 2] if n % 2 else (srt[n // 2 - 1] + srt[n // 2]) / 2.0
        if med < best or best_k < 0:
            best, best_k = med, k
    return best_k


@nb.njit(cache=True)
def _pairwise_mean(a: np.ndarray) -> float:
    """numpy's ``a.mean()`` of a float64 array."""
    return _pairwise_sum(a) / len(a)


@nb.njit(cache=True)
def _pairwise_sum(a: np.ndarray) -> float:
    """numpy's ``a.sum()`` of a float64 array: its pairwise summation (blocks of up to 128
    summed eight ways, larger arrays split in two at a multiple of 8), with the recursion kept
    on a stack (numba's cache and recursion do not mix)."""
    n = len(a)
    if n <= 128:
        return _block_sum(a, 0, n)
    los, ns = np.empty(64, np.int64), np.empty(64, np.int64)
    right, left = np.zeros(64, np.bool_), np.empty(64)
    top, los[0], ns[0] = 0, 0, n
    ret, returned = 0.0, False
    while True:
        lo, m = los[top], ns[top]
        half = m // 2 - (m // 2) % 8
        if returned:  # a half of this frame came back with its sum
            if not right[top]:
                left[top], right[top] = ret, True
                top += 1
                los[top], ns[top], right[top], returned = lo + half, m - half, False, False
                continue
            ret = left[top] + ret
        elif m <= 128:
            ret = _block_sum(a, lo, m)
        else:
            top += 1
            los[top], ns[top], right[top] = lo, half, False
            continue
        if top == 0:
            return ret
        top -= 1
        returned = True


@nb.njit(cache=True)
def _block_sum(a: np.ndarray, lo: int, n: int) -> float:
    """numpy's pairwise sum of ``a[lo:lo + n]``, n <= 128: one by one under 8, else eight
    running sums, combined in pairs, then the rest."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r = a[lo:lo + 8].copy()
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@nb.njit(cache=True)
def _regions(lab: np.ndarray, count: int, diff: np.ndarray, where: np.ndarray,
             min_windows: int, half: np.ndarray, w: int, h: int
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per label of a labelling of the windows: its size; and for each label from 1 with at
    least ``min_windows`` windows, in label order, its box around the windows' points
    ``where`` (widened by ``half``, within the image) and its mean ``diff``: the numpy
    reductions of the first version with the same operations in the same order (a min or
    max with a NaN is NaN, np.maximum and np.minimum keep a -0.0 they are given), compiled."""
    sizes = np.zeros(count, np.int64)
    for i in range(len(lab)):
        sizes[lab[i]] += 1
    m = 0
    for k in range(1, count):
        m += sizes[k] >= min_windows
    boxes, scores = np.empty((m, 4)), np.empty(m)
    vals = np.empty(len(lab))
    r = 0
    for k in range(1, count):
        if sizes[k] < min_windows:
            continue
        lo = np.full(2, np.inf)
        hi = np.full(2, -np.inf)
        n = 0
        for i in range(len(lab)):
            if lab[i] != k:
                continue
            vals[n] = diff[i]
            n += 1
            for d in range(2):
                v = where[i, d]
                if lo[d] == lo[d] and (v != v or v < lo[d]):
                    lo[d] = v
                if hi[d] == hi[d] and (v != v or v > hi[d]):
                    hi[d] = v
        x0, y0 = lo[0] - half[0], lo[1] - half[1]
        x0 = x0 if (x0 >= 0.0 or x0 != x0) else 0.0
        y0 = y0 if (y0 >= 0.0 or y0 != y0) else 0.0
        x1, y1 = hi[0] + half[0], hi[1] + half[1]
        x1 = x1 if (x1 <= w - 1 or x1 != x1) else float(w - 1)
        y1 = y1 if (y1 <= h - 1 or y1 != y1) else float(h - 1)
        boxes[r, 0], boxes[r, 1], boxes[r, 2], boxes[r, 3] = x0, y0, x1 - x0, y1 - y0
        scores[r] = _pairwise_mean(vals[:n])
        r += 1
    return sizes, boxes, scores


def detection_centers(cfg: ObstacleConfig, size: tuple[int, int]) -> np.ndarray:
    """The detection grid's window centres (windows, 2) x, y in pixels, for an image of
    ``size`` (rows, columns): what tracker/obstacles' ``windows`` are points of."""
    ys, xs = grid(TrackerConfig(rows=cfg.rows, cols=cfg.cols, subpixel=True), *size)
    return np.stack([xs + BLOCK / 2 - 0.5, ys + BLOCK / 2 - 0.5], -1).astype(float)


@dataclass
class ObstacleDetector:
    """Flags windows whose flow differs from the expected field and groups them (§4.3(a)).

    One frame's motion at this robot's speed (4 mm) moves an obstacle's image barely more than
    the floor's behind it, so the detection grid is matched over ``baseline`` frames: from the
    frame ``baseline`` frames back to this one, each search area centred on the floor's expected
    displacement (the sum of the expected fields of the frames between), sub-pixel.
    """

    cfg: ObstacleConfig
    model: ExpectedFlow
    flow_centers: np.ndarray  # (49, 2) the 7x7 flow grid's window centres
    image_size: tuple[int, int]
    grid_cfg: TrackerConfig = field(init=False)
    centers: np.ndarray = field(init=False)  # (windows, 2) detection grid centres
    spacing: np.ndarray = field(init=False)  # (2,) distance between windows, x and y
    ring: deque = field(init=False)
    held: list = field(default_factory=list)  # [box, score, frames left]
    geometry: FloorGeometry | None = None  # with it, floor sightings and the obstacle memory
    memory_cfg: MemoryConfig = field(default_factory=MemoryConfig)

    def __post_init__(self) -> None:
        h, w = self.image_size
        self.grid_cfg = TrackerConfig(rows=self.cfg.rows, cols=self.cfg.cols, subpixel=True)
        ys, xs = grid(self.grid_cfg, h, w)
        self.ys, self.xs = ys, xs
        self.centers = detection_centers(self.cfg, self.image_size)
        # this frame's floor sightings (centres, radii): empty until one is made
        self.sightings: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 2)), np.zeros(0))
        c = self.centers.reshape(self.cfg.rows, self.cfg.cols, 2)
        self.spacing = np.array([
            (c[0, -1, 0] - c[0, 0, 0]) / max(self.cfg.cols - 1, 1),
            (c[-1, 0, 1] - c[0, 0, 1]) / max(self.cfg.rows - 1, 1)])
        self.expected_all = self.model.at(self.centers)
        self.expected_flow = self.model.at(self.flow_centers.reshape(-1, 2).astype(float))
        self.ring = deque(maxlen=self.cfg.baseline + 1)
        self.memory = (ObstacleMemory(self.memory_cfg, self.geometry)
                       if self.geometry is not None else None)
        self.reset()

    def reset(self) -> None:
        """A new episode: the robot stands still, nothing is held, no past frames."""
        self.field_now = self.expected_all[STOP_ACTION].copy()
        self.flow_now = self.expected_flow[STOP_ACTION].copy()
        self.ring.clear()
        self.held = []
        if self.memory is not None:
            self.memory.reset()

    def update(self, image: np.ndarray, flow_vectors: np.ndarray, flow_valid: np.ndarray,
               action: int | None, exclude: tuple[float, float, float, float] | None = None
               ) -> Candidates:
        """This frame's candidates. ``flow_vectors``/``flow_valid`` are its 7x7 flow field
        (motion from the previous frame), ``action`` the command that caused it (None:
        unknown); ``exclude``, a box (the tracked target), is not searched. A frame of another
        size than the camera's starts the detection over and has no candidates."""
        self.sightings = (np.zeros((0, 2)), np.zeros(0))  # until this frame makes some
        if image.shape != tuple(self.image_size):
            self.reset()
            n = len(self.centers)
            return Candidates(boxes=np.zeros((0, 4), np.float32), scores=np.zeros(0, np.float32),
                              flagged=np.zeros(n, bool))
        if action is not None:
            mu = blend(flow_vectors.reshape(-1, 2), flow_valid.reshape(-1), self.flow_now,
                       self.expected_flow[action])
            self.flow_now = self.flow_now + mu * (self.expected_flow[action] - self.flow_now)
            self.field_now = self.field_now + mu * (self.expected_all[action] - self.field_now)
        if self.memory is not None:
            self.memory.step(action, mu if action is not None else 0.0)
        motion = self.memory.motion.copy() if self.memory is not None else np.zeros(2)
        self.ring.append((image, self.field_now.copy(), motion))
        n = len(self.centers)
        flagged, diff = np.zeros(n, bool), np.zeros(n)
        moved = np.zeros((n, 2))
        if len(self.ring) == self.ring.maxlen:
            expected = sum(f for _, f, _ in list(self.ring)[1:])  # (windows, 2) dx, dy
            flow = compute_flow(self.grid_cfg, self.ring[0][0], image,
                                offsets=np.round(expected[:, ::-1]))
            vec = flow.vectors.reshape(-1, 2).astype(float)
            diff = np.linalg.norm(vec - expected, axis=1)
            limit = self.cfg.threshold + self.cfg.relative * np.linalg.norm(expected, axis=1)
            flagged = flow.valid.reshape(-1) & (diff > limit)
            if self.geometry is not None:
                # and unlike the floor: a window whose motion is the floor's under the robot's
                # own motion through the learned camera is floor, whatever the quadratic
                # carried from the 7x7 pmvf says there (it strays at the image's corners when
                # the floor's flow is large: a steep camera or a wide lens)
                floor = floor_motion(self.geometry, self.centers, self._motions())
                off = np.linalg.norm(vec - floor, axis=1)
                near_floor = np.isfinite(off) & (off <= limit)
                flagged &= ~near_floor
            moved = vec
            if exclude is not None:
                bx, by, bw, bh = exclude
                cx, cy = (self.centers + moved)[:, 0], (self.centers + moved)[:, 1]
                mx, my = self.spacing / 2
                flagged &= ~((cx > bx - mx) & (cx < bx + bw + mx)
                             & (cy > by - my) & (cy < by + bh + my))
        boxes, scores, flagged, groups = self._group(flagged, diff, self.centers + moved)
        base = self._sight(boxes, groups, moved) if self.memory is not None else np.full(
            len(boxes), -1.0, np.float32)
        boxes, scores, base = self._hold(boxes, scores, base)
        memory = self.memory.table() if self.memory is not None else np.zeros((0, 4), np.float32)
        return Candidates(boxes=boxes, scores=scores, flagged=flagged, memory=memory, base=base,
                          motion=motion.astype(np.float32))

    def _motions(self) -> np.ndarray:
        """(baseline, 2) the robot's own motion (tau, rho) over each frame of the baseline."""
        return np.array([m for _, _, m in list(self.ring)[1:]])

    def _sight(self, boxes: np.ndarray, groups: list[np.ndarray], moved: np.ndarray
               ) -> np.ndarray:
        """Each candidate's place on the floor by motion parallax: its windows' points, where
        their motion over the baseline puts them under the robot's own motion, give its near
        side; its width there, its radius. The memory sees them; the rows where each meets the
        floor are returned (-1 where the motion could not tell)."""
        base = np.full(len(boxes), -1.0, np.float32)
        self.sightings = (np.zeros((0, 2)), np.zeros(0))
        if not groups or len(self.ring) < self.ring.maxlen:
            return base
        g = self.geometry
        motions = self._motions()
        if float(motions[:, 0].sum()) < 0.02:  # too little forward motion: no parallax
            return base
        everyone = np.concatenate(groups)
        xy, z, ok = parallax_points(g, self.centers[everyone], moved[everyone], motions)
        place = dict(zip(everyone.tolist(), range(len(everyone)), strict=True))
        cs, rs = [], []
        s, c = np.sin(g.tilt), np.cos(g.tilt)
        for j, sel in enumerate(groups):
            rows = np.array([place[i] for i in sel.tolist()])
            good = rows[ok[rows]]
            if len(good) < 2:
                continue
            near = np.median(xy[good], axis=0)
            depth = float(np.median(c * xy[good, 0] - s * (z[good] - 1.0)))
            r = float(boxes[j][2]) / 2 * depth / g.focal
            rng = float(np.hypot(*near))
            if not rng > 0.3:
                continue
            cs.append(near * (rng + r) / rng)
            rs.append(r)
            row = float(g.project(np.array(near[0]), np.array(near[1]))[1])
            base[j] = row if np.isfinite(row) else -1.0
        self.sightings = (np.array(cs).reshape(-1, 2), np.array(rs))
        self.memory.see(*self.sightings)
        return base

    def _group(self, flagged: np.ndarray, diff: np.ndarray, where: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray]]:
        """Connected regions of flagged windows with at least ``min_windows``: their boxes,
        scores, the windows kept in them, and each box's windows (largest box first)."""
        grid_mask = flagged.reshape(self.cfg.rows, self.cfg.cols).astype(np.uint8)
        count, lab = cv2.connectedComponents(grid_mask, connectivity=8)
        lab = lab.ravel()
        h, w = self.image_size
        sizes, boxes, scores = _regions(lab, count, np.ascontiguousarray(diff, np.float64),
                                        np.ascontiguousarray(where, np.float64),
                                        self.cfg.min_windows, self.spacing / 2, w, h)
        big = sizes >= self.cfg.min_windows
        big[0] = False  # label 0: the windows not flagged
        labels = np.flatnonzero(big)
        order = np.argsort(-boxes[:, 2] * boxes[:, 3]) if len(boxes) else []
        return (boxes[order].astype(np.float32).reshape(-1, 4),
                scores[order].astype(np.float32), big[lab],
                [np.flatnonzero(lab == labels[i]) for i in order])

    def _hold(self, boxes: np.ndarray, scores: np.ndarray, base: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Track each candidate once found (§4.3(a): "this region is tracked by multiple
        templates each of which tracks the inside of the moving obstacle region"): the blocks
        of the detection grid inside its box are matched from the last frame to this one, and
        the box follows their median motion and spread. A tracked region seen again by flow
        difference is replaced by the new candidate; one not seen again for ``hold`` frames,
        or left with no block in view, is dropped."""
        old = []
        for box, score, left in self.held:
            cx, cy = box[0] + box[2] / 2, box[1] + box[3] / 2
            if left > 0 and not any(abs(cx - (b[0] + b[2] / 2)) < (box[2] + b[2]) / 2
                                    and abs(cy - (b[1] + b[3] / 2)) < (box[3] + b[3]) / 2
                                    for b in boxes):  # not seen again this frame
                old.append((box, score, left))
        kept = []
        if old and len(self.ring) > 1:
            c = self.centers
            inside = [(c[:, 0] >= b[0]) & (c[:, 0] <= b[0] + b[2]) & (c[:, 1] >= b[1])
                      & (c[:, 1] <= b[1] + b[3]) for b, _, _ in old]
            blocks = np.flatnonzero(np.any(inside, axis=0))
            if len(blocks):  # one match of every tracked block, last frame to this one
                dy, dx, _, ok = flow_at(self.grid_cfg, self.ring[-2][0], self.ring[-1][0],
                                        self.ys[blocks], self.xs[blocks])
                vec = np.full((len(c), 2), np.nan)
                vec[blocks] = np.where(ok[:, None], np.c_[dx, dy], np.nan)
                for (box, score, left), sel in zip(old, inside, strict=True):
                    moved = self._follow(box, c[sel], vec[sel])
                    if moved is not None:
                        kept.append([moved, score, left - 1])
        self.held = [[b.astype(float), float(s), self.cfg.hold] for b, s in zip(
            boxes, scores, strict=True)] + kept
        if not kept:
            return boxes, scores, base
        out = np.vstack([boxes, np.array([k[0] for k in kept], np.float32)]).astype(np.float32)
        sc = np.concatenate([scores, np.array([k[1] for k in kept], np.float32)])
        bs = np.concatenate([base, np.full(len(kept), -1.0, np.float32)])
        order = np.argsort(-out[:, 2] * out[:, 3], kind="stable")
        return out[order], sc[order], bs[order]

    def _follow(self, box: np.ndarray, pts: np.ndarray, vec: np.ndarray) -> np.ndarray | None:
        """The box moved with its blocks (centres ``pts``, motion ``vec``, NaN where no valid
        match); None when none of them matched or the box left the image."""
        h_img, w_img = self.image_size
        out = np.empty(4)
        if not _followed(np.ascontiguousarray(box, np.float64),
                         np.ascontiguousarray(pts, np.float64),
                         np.ascontiguousarray(vec, np.float64), float(w_img), float(h_img), out):
            return None
        return out


@nb.njit(cache=True)
def _followed(box: np.ndarray, pts: np.ndarray, vec: np.ndarray, w_img: float, h_img: float,
              out: np.ndarray) -> bool:
    """The box moved by its matched blocks' median motion and grown by the spread of their
    motion about their centre (the region grows as it comes nearer), within the image, into
    ``out``; False when no block matched or the box left the image. The numpy version's
    operations in its order (np.median's mean of the middle two, the sequential sum of a mean
    over rows, the pairwise sums of a column), compiled."""
    ok = np.isfinite(vec[:, 0])
    m = int(ok.sum())
    if m == 0:
        return False
    v, p = vec[ok], pts[ok]
    d = np.empty(2)
    for k in range(2):
        srt = np.sort(v[:, k])
        d[k] = srt[m // 2] if m % 2 else ((0.0 + srt[m // 2 - 1]) + srt[m // 2]) / 2.0
    grow = np.ones(2)
    if m >= 3:
        mean = np.zeros(2)
        for i in range(m):
            mean[0] += p[i, 0]
            mean[1] += p[i, 1]
        mean /= m
        for k in range(2):
            rel = p[:, k] - mean[k]
            den = _pairwise_sum(rel * rel)
            if den > 1.0:
                grow[k] = 1.0 + _pairwise_sum(rel * (v[:, k] - d[k])) / den
    for k in range(2):  # np.clip(grow, 0.95, 1.08)
        grow[k] = min(max(grow[k], 0.95), 1.08)
    x, y, w, h = box[0], box[1], box[2], box[3]
    nw, nh = w * grow[0], h * grow[1]
    nx = x + d[0] - (nw - w) / 2
    ny = y + d[1] - (nh - h) / 2
    x0 = nx if not 0.0 > nx else 0.0  # Python's max(nx, 0.0): the first of equals, a NaN kept
    y0 = ny if not 0.0 > ny else 0.0
    x1 = nx + nw if not w_img - 1.0 < nx + nw else w_img - 1.0
    y1 = ny + nh if not h_img - 1.0 < ny + nh else h_img - 1.0
    if x1 - x0 < 2 or y1 - y0 < 2:
        return False
    out[0], out[1], out[2], out[3] = x0, y0, x1 - x0, y1 - y0
    return True

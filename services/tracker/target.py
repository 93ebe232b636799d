"""The target tracking routine (§4.2.1): reference block images at 3 scales and 11 rotations
made from the first view, matched in a window around the last position, and a whole-image
search when the target is lost.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from roboinfant.runtime.config import doc
from roboinfant.science.actions import TARGET_LARGE_PX, TARGET_SMALL_PX
from roboinfant.tracker import correlation


@dataclass
class TargetConfig:
    """Target routine settings."""

    scales: tuple[float, ...] = doc("scales around the current size", (0.94, 1.0, 1.06))
    rotations: int = doc("rotations of the reference, spread over +-max_rotation", 11)
    max_rotation: float = doc("largest rotation of the reference, degrees", 25.0)
    min_corr: float = doc("normalised correlation needed to call the target found", 0.85)
    reacquire_corr: float = doc("correlation needed to re-find a lost target anywhere", 0.92)
    margin: float = doc("search window margin around the last box, in target sizes", 0.4)
    rotation_window: int = doc("px around the last rotation's best position where every "
                               "rotation is matched (0: every rotation over the whole window)",
                               3)
    min_size: float = doc("smallest target diameter searched when lost, px", 26.0)
    max_size: float = doc("largest target diameter searched when lost, px", 90.0)
    small: float = doc("diameter below which the size level is small (far), px", TARGET_SMALL_PX)
    large: float = doc("diameter above which the size level is large (near), px", TARGET_LARGE_PX)


@dataclass
class Seen:
    """One frame's result of the routine."""

    found: bool
    lost_side: str
    x: float
    y: float
    size: float
    size_level: int
    score: float


def size_level(cfg: TargetConfig, size: float) -> int:
    """0 small (far), 1 medium, 2 large (near)."""
    return 0 if size < cfg.small else (2 if size > cfg.large else 1)


@dataclass
class TargetTracker:
    """Tracks the target selected once by the operator's box."""

    cfg: TargetConfig
    reference: np.ndarray | None = None
    x: float = 0.0
    y: float = 0.0
    size: float = 0.0
    found: bool = False
    rotation: int | None = None  # the rotation that matched last (None: the unrotated one)
    _cache: dict = field(default_factory=dict)

    def select(self, image: np.ndarray, box: tuple[float, float, float, float]) -> None:
        """Take the reference from the operator's box (x, y, w, h) of ``image`` (§4.2.1)."""
        bx, by, bw, bh = box
        side = int(round(max(bw, bh)))
        x0, y0 = int(round(bx + bw / 2 - side / 2)), int(round(by + bh / 2 - side / 2))
        h, w = image.shape
        if side < 8 or x0 < 0 or y0 < 0 or x0 + side > w or y0 + side > h:
            raise ValueError(f"target box {box} is not wholly inside the image")
        self.reference = image[y0:y0 + side, x0:x0 + side].copy()
        self.x, self.y, self.size, self.found = bx + bw / 2, by + bh / 2, float(side), True
        self.rotation = None
        self._cache.clear()

    def templates(self, size: float, rotations: bool = True
                  ) -> list[tuple[float, np.ndarray, np.ndarray]]:
        """(diameter, template, disc mask) triples: the reference resized to ``size`` x scales
        and rotated; the mask keeps the target's disc only (no background)."""
        assert self.reference is not None
        key = (int(round(size)), rotations)
        if key in self._cache:
            return self._cache[key]
        out = []
        angles = (np.linspace(-self.cfg.max_rotation, self.cfg.max_rotation, self.cfg.rotations)
                  if rotations else [0.0])
        for sc in (self.cfg.scales if rotations else (1.0,)):
            d = max(int(round(size * sc)), 8)
            img = cv2.resize(self.reference, (d, d), interpolation=cv2.INTER_AREA)
            mask = np.zeros((d, d), np.uint8)
            cv2.circle(mask, (d // 2, d // 2), max(d // 2 - 1, 2), 255, -1)
            for a in angles:
                m = cv2.getRotationMatrix2D(((d - 1) / 2, (d - 1) / 2), float(a), 1.0)
                rot = cv2.warpAffine(img, m, (d, d), flags=cv2.INTER_LINEAR,
                                     borderMode=cv2.BORDER_REPLICATE)
                out.append((float(d), rot, mask))
        return self._keep(key, out)

    KEPT = 64  # templates and inner squares kept, by size (the oldest go first)

    def _keep(self, key: tuple, value: Any) -> Any:
        self._cache[key] = value
        if len(self._cache) > self.KEPT:
            self._cache.pop(next(iter(self._cache)))
        return value

    def _match(self, image: np.ndarray, region: tuple[int, int, int, int],
               cands: list[tuple[float, np.ndarray, np.ndarray]], masked: bool = True
               ) -> tuple[float, float, float, float]:
        return self._best(image, region, cands, masked)[0]

    def _best(self, image: np.ndarray, region: tuple[int, int, int, int],
              cands: list[tuple[float, np.ndarray, np.ndarray]], masked: bool = True,
              stacked: np.ndarray | None = None
              ) -> tuple[tuple[float, float, float, float], int]:
        """The best (correlation, x, y, diameter) of the candidates in ``region``, and which
        candidate gave it (-1: none fitted); ``stacked``: their templates as one array, if
        the caller keeps it."""
        x0, y0, x1, y1 = region
        sub = image[y0:y1, x0:x1]
        best, which = (-2.0, 0.0, 0.0, 0.0), -1
        if (not masked and len(cands) > 1 and len({c[1].shape for c in cands}) == 1
                and correlation.direct_many(sub.shape, cands[0][1].shape)):
            # the rotations of one size, few positions: all in one call, the best of all
            # at once (the first of equal scores, in candidate then row-major order, as the
            # loop below keeps)
            th, tw = cands[0][1].shape
            if th > sub.shape[0] or tw > sub.shape[1]:
                return best, which
            res = correlation.ccoeff_normed_many(
                sub, [c[1] for c in cands] if stacked is None else stacked)
            res[~np.isfinite(res)] = -1.0
            flat = res.reshape(len(cands), -1)
            at = flat.argmax(axis=1)
            scores = flat[np.arange(len(cands)), at]
            k = int(scores.argmax())
            y, x = divmod(int(at[k]), res.shape[2])
            return (float(scores[k]), x0 + x + (tw - 1) / 2, y0 + y + (th - 1) / 2,
                    cands[k][0]), k
        for k, (d, tpl, mask) in enumerate(cands):
            th, tw = tpl.shape
            if th > sub.shape[0] or tw > sub.shape[1]:
                continue
            if masked and correlation.direct(sub.shape, tpl.shape):  # few positions
                res = correlation.ccoeff_normed(sub, tpl, mask)
            else:
                res = (cv2.matchTemplate(sub, tpl, cv2.TM_CCOEFF_NORMED, mask=mask) if masked
                       else cv2.matchTemplate(sub, tpl, cv2.TM_CCOEFF_NORMED))
            res[~np.isfinite(res)] = -1.0
            _, mx, _, loc = cv2.minMaxLoc(res)
            if mx > best[0]:
                best, which = (mx, x0 + loc[0] + (tw - 1) / 2, y0 + loc[1] + (th - 1) / 2, d), k
        return best, which

    def _inner(self, size: float) -> tuple[list[tuple[float, np.ndarray, np.ndarray]],
                                           np.ndarray]:
        """The square inscribed in the disc of each rotation's template at ``size`` (only
        target pixels; fast to match), and those squares as one array (kept per size)."""
        key = (int(round(size)), "inner")
        found = self._cache.get(key)
        if found is not None:
            return found
        n_rot, mid = self.cfg.rotations, len(self.cfg.scales) // 2
        out = []
        for d, tpl, mask in self.templates(size)[mid * n_rot:(mid + 1) * n_rot]:
            n = tpl.shape[0]
            k = max(int(n / 1.4142) - 1, 5)
            o = (n - k) // 2
            out.append((d, np.ascontiguousarray(tpl[o:o + k, o:o + k]), mask))
        return self._keep(key, (out, np.stack([c[1] for c in out])))

    def _track(self, image: np.ndarray, x: float, y: float, size: float, margin: float
               ) -> tuple[float, float, float, float]:
        """Position and rotation by the inner squares at this size, then the size by the
        masked discs at 3 scales around that position."""
        h, w = image.shape
        r = size * (0.5 + margin)
        region = (max(int(x - r), 0), max(int(y - r), 0), min(int(x + r) + 1, w),
                  min(int(y + r) + 1, h))
        n_rot = self.cfg.rotations
        full = self.templates(size)
        # the rotation that matched best is the one that found the position (matching each
        # rotation again around that position, as this once did, picks the same one)
        (corr, x1, y1, _), best_rot = self._position(image, region, *self._inner(size))
        if corr < self.cfg.min_corr:
            return corr, x1, y1, size
        scaled = [full[k * n_rot + best_rot] for k in range(len(self.cfg.scales))]
        rr = size * 0.5 * max(self.cfg.scales) + 3
        local = (max(int(x1 - rr), 0), max(int(y1 - rr), 0), min(int(x1 + rr) + 1, w),
                 min(int(y1 + rr) + 1, h))
        fits = [self._match(image, local, [c]) for c in scaled]
        k = int(np.argmax([f[0] for f in fits]))
        c2, x2, y2, d2 = fits[k]
        if c2 < self.cfg.min_corr:
            return corr, x1, y1, size
        if 0 < k < len(fits) - 1:  # a parabola through the three scores: a continuous size
            a, b, c = fits[k - 1][0], fits[k][0], fits[k + 1][0]
            den = a - 2 * b + c
            off = 0.5 * (a - c) / den if den < 0 else 0.0
            lo, hi = fits[k - 1][3], fits[k + 1][3]
            d2 = d2 + float(np.clip(off, -1, 1)) * (hi - lo) / 2
        return c2, x2, y2, d2

    def _position(self, image: np.ndarray, region: tuple[int, int, int, int],
                  inner: list[tuple[float, np.ndarray, np.ndarray]],
                  stacked: np.ndarray | None = None
                  ) -> tuple[tuple[float, float, float, float], int]:
        """The best (correlation, x, y, diameter) of the rotations' inner squares in
        ``region`` (``stacked``: the squares as one array), and its rotation. Coarse to fine:
        the rotation that matched last over the whole window, then every rotation within
        ``rotation_window`` px of its best position (the ball's pattern turns a few degrees a
        frame). If that finds no match good enough, every rotation over the whole window, as
        with ``rotation_window`` 0."""
        near = self.cfg.rotation_window
        if near > 0:
            last = len(inner) // 2 if self.rotation is None else self.rotation
            (_, xa, ya, _), got = self._best(image, region, [inner[last]], masked=False)
            if got >= 0:
                k = inner[last][1].shape[0]
                x0, y0 = int(round(xa - (k - 1) / 2)), int(round(ya - (k - 1) / 2))
                window = (max(x0 - near, region[0]), max(y0 - near, region[1]),
                          min(x0 + k + near, region[2]), min(y0 + k + near, region[3]))
                best, rot = self._best(image, window, inner, masked=False, stacked=stacked)
                if best[0] >= self.cfg.min_corr:
                    self.rotation = rot
                    return best, rot
        best, rot = self._best(image, region, inner, masked=False, stacked=stacked)
        if rot >= 0:
            self.rotation = rot
        return best, rot

    def update(self, image: np.ndarray) -> Seen:
        """Find the target in a new frame: near the last position, else in the whole image."""
        if self.reference is None:
            return Seen(False, "none", 0.0, 0.0, 0.0, 0, 1.0)
        h, w = image.shape
        corr = -1.0
        if self.found:
            corr, x, y, d = self._track(image, self.x, self.y, self.size, self.cfg.margin)
        if corr < self.cfg.min_corr:  # lost: search the whole (half-size) image, then refine
            small = cv2.pyrDown(image)
            sizes = np.geomspace(self.cfg.min_size, self.cfg.max_size, 8) / 2
            cands = [c for s in sizes for c in self.templates(float(s), rotations=False)]
            _, x, y, d = self._match(small, (0, 0, small.shape[1], small.shape[0]), cands,
                                     masked=False)
            corr, x, y, d = self._track(image, 2 * x + 0.5, 2 * y + 0.5, 2 * d, 0.15)
            if corr < self.cfg.reacquire_corr:
                corr = min(corr, self.cfg.min_corr - 1e-6)  # not sure enough: stay lost
        inside = d / 2 - 1 <= x <= w - d / 2 and d / 2 - 1 <= y <= h - d / 2
        if corr >= self.cfg.min_corr and inside:
            self.x, self.y, self.size, self.found = x, y, d, True
            return Seen(True, "none", x, y, d, size_level(self.cfg, d), max(0.0, 1.0 - corr))
        self.found = False
        side = "left" if self.x < w / 2 else "right"
        return Seen(False, side, self.x, self.y, self.size, size_level(self.cfg, self.size),
                    max(0.0, 1.0 - corr))

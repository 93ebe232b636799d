"""Normalised correlation (OpenCV's ``TM_CCOEFF_NORMED``) computed directly, compiled, for the
target routine's small searches: the size fit's masked discs, a few dozen positions each, where
OpenCV's masked matching (several transform-based correlations) costs 2-4 times more than the
sums themselves; and the rotations of one size together, unmasked, their window sums shared.
One unmasked template at a time, OpenCV is as quick. Pure.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# the direct sums cost about the same per position and template pixel; OpenCV's masked matching
# (several transform-based correlations) a few hundred µs and a little more per template pixel.
# The direct sums are used up to positions x pixels of DIRECT_WORK + DIRECT_WORK_PER_PIXEL x
# pixels (measured on a 2-core AMD EPYC with AVX2: `benchmarks/bench_target.py`)
DIRECT_WORK = 300_000
DIRECT_WORK_PER_PIXEL = 250
DIRECT_MANY_WORK = 100_000  # the same, unmasked, several templates at once


@nb.njit(cache=True)
def _spread(s: float, ss: float, n: float) -> float:
    return ss - s * s / n  # n times the variance


@nb.njit(cache=True)
def _score(si: float, sii: float, sti: float, st: float, t_var: float, n: float) -> float:
    den = math.sqrt(max(_spread(si, sii, n), 0.0) * t_var)
    return (sti - st * si / n) / den if den > 1e-6 else -1.0


@nb.njit(cache=True, fastmath={"reassoc"})
def _ccoeff_normed(image: np.ndarray, tpl: np.ndarray, mask: np.ndarray) -> np.ndarray:
    th, tw = tpl.shape
    rows, cols = image.shape[0] - th + 1, image.shape[1] - tw + 1
    m = mask.astype(np.float64)  # 0 or 1
    mt = m * tpl.astype(np.float64)
    n = max(m.sum(), 1.0)
    st, stt = mt.sum(), (mt * mt).sum()
    t_var = _spread(st, stt, n)
    img = image.astype(np.float64)
    out = np.empty((rows, cols), np.float32)
    for y in range(rows):
        for x in range(cols):
            # sums of products of integers below 2^53: exact in any order (``reassoc``
            # lets them be summed in vector lanes); the score's own arithmetic is not reordered
            si = sii = sti = 0.0
            for i in range(th):
                for j in range(tw):
                    v = img[y + i, x + j]
                    w = m[i, j] * v
                    si += w
                    sii += w * v
                    sti += mt[i, j] * v
            out[y, x] = _score(si, sii, sti, st, t_var, n)
    return out


@nb.njit(cache=True, fastmath={"reassoc"})
def _ccoeff_many(image: np.ndarray, tpls: np.ndarray) -> np.ndarray:
    count, th, tw = tpls.shape
    h, w = image.shape
    rows, cols = h - th + 1, w - tw + 1
    img = image.astype(np.float64)
    box = np.zeros((h + 1, w + 1))  # integral images of I and I^2: window sums in 4 reads
    box2 = np.zeros((h + 1, w + 1))
    for y in range(h):
        for x in range(w):
            v = img[y, x]
            box[y + 1, x + 1] = box[y, x + 1] + box[y + 1, x] - box[y, x] + v
            box2[y + 1, x + 1] = box2[y, x + 1] + box2[y + 1, x] - box2[y, x] + v * v
    n = float(th * tw)
    out = np.empty((count, rows, cols), np.float32)
    for k in range(count):
        t = tpls[k].astype(np.float64)
        st, stt = t.sum(), (t * t).sum()
        t_var = _spread(st, stt, n)
        for y in range(rows):
            for x in range(cols):
                sti = 0.0
                for i in range(th):
                    for j in range(tw):
                        sti += t[i, j] * img[y + i, x + j]
                si = box[y + th, x + tw] - box[y, x + tw] - box[y + th, x] + box[y, x]
                sii = box2[y + th, x + tw] - box2[y, x + tw] - box2[y + th, x] + box2[y, x]
                out[k, y, x] = _score(si, sii, sti, st, t_var, n)
    return out


def ccoeff_normed_many(image: np.ndarray, tpls: list[np.ndarray]) -> np.ndarray:
    """(len(tpls), rows, cols): ``ccoeff_normed`` of each of several templates of one size,
    unmasked, over the same image (its window sums computed once)."""
    return _ccoeff_many(np.ascontiguousarray(image, np.uint8), np.ascontiguousarray(
        np.stack(tpls), np.uint8))


def _small(image_shape: tuple[int, ...], tpl_shape: tuple[int, ...], work: int) -> bool:
    positions = (image_shape[0] - tpl_shape[0] + 1) * (image_shape[1] - tpl_shape[1] + 1)
    fits = image_shape[0] >= tpl_shape[0] and image_shape[1] >= tpl_shape[1]
    return fits and positions * tpl_shape[0] * tpl_shape[1] <= work


def direct_many(image_shape: tuple[int, ...], tpl_shape: tuple[int, ...]) -> bool:
    """Whether ``ccoeff_normed_many`` is the quicker way for these unmasked searches."""
    return _small(image_shape, tpl_shape, DIRECT_MANY_WORK)


def ccoeff_normed(image: np.ndarray, tpl: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(rows - th + 1, cols - tw + 1) Pearson correlations of the uint8 template with each
    window of the uint8 image, over the template's ``mask`` (non-zero: used); -1 where the
    window or the template is flat. OpenCV's ``TM_CCOEFF_NORMED`` with a binary mask."""
    return _ccoeff_normed(np.ascontiguousarray(image, np.uint8),
                          np.ascontiguousarray(tpl, np.uint8), np.ascontiguousarray(mask != 0))


def direct(image_shape: tuple[int, ...], tpl_shape: tuple[int, ...]) -> bool:
    """Whether the direct sums are the quicker way for this masked search (few positions)."""
    pixels = tpl_shape[0] * tpl_shape[1]
    return _small(image_shape, tpl_shape, DIRECT_WORK + DIRECT_WORK_PER_PIXEL * pixels)


def warm_up() -> None:
    """Load the compiled kernels once, so that a service's first frame is as quick as the
    others."""
    tpl = np.arange(64, dtype=np.uint8).reshape(8, 8)
    ccoeff_normed(np.zeros((9, 9), np.uint8), tpl, tpl > 8)
    ccoeff_normed_many(np.zeros((9, 9), np.uint8), [tpl, tpl])

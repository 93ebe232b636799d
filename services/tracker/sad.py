"""Full-search SAD block matching, the paper's D[i, j] (§2(c)), compiled with numba.

Windows are laid out along the last (contiguous) axis so the inner loop is one long SIMD loop
over windows; uint8 absolute differences accumulate in uint16 (64 * 255 < 65536).
"""

from __future__ import annotations

import numba as nb
import numpy as np

BLOCK = 8
SEARCH = 16
HALF = SEARCH // 2  # displacements -HALF .. SEARCH - HALF - 1


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _sad_surfaces(prev: np.ndarray, cur: np.ndarray, ys: np.ndarray, xs: np.ndarray,
                  oy: np.ndarray, ox: np.ndarray, out: np.ndarray) -> None:
    n = ys.shape[0]
    ref = np.empty((BLOCK, BLOCK, n), np.uint8)
    reg = np.empty((BLOCK + SEARCH - 1, BLOCK + SEARCH - 1, n), np.uint8)
    for w in range(n):
        y0 = ys[w]
        x0 = xs[w]
        for k in range(BLOCK):
            for l in range(BLOCK):
                ref[k, l, w] = prev[y0 + k, x0 + l]
        for a in range(BLOCK + SEARCH - 1):
            for b in range(BLOCK + SEARCH - 1):
                reg[a, b, w] = cur[y0 + oy[w] - HALF + a, x0 + ox[w] - HALF + b]
    s = np.empty(n, np.uint16)
    for i in range(SEARCH):
        for j in range(SEARCH):
            s[:] = 0
            for k in range(BLOCK):
                for l in range(BLOCK):
                    r = ref[k, l]
                    m = reg[i + k, j + l]
                    for w in range(n):
                        a = r[w]
                        b = m[w]
                        s[w] += np.uint16(max(a, b) - min(a, b))
            out[i * SEARCH + j] = s


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _best(out: np.ndarray, best: np.ndarray, second: np.ndarray, arg: np.ndarray) -> None:
    """Per window: minimum SAD, its index, and the minimum outside its 3x3 neighbourhood.

    Loops run displacement-outer, window-inner so the compiler vectorises over windows.
    """
    n = out.shape[1]
    for w in range(n):
        best[w] = 1 << 30
        second[w] = 1 << 30
        arg[w] = 0
    for q in range(SEARCH * SEARCH):
        row = out[q]
        for w in range(n):
            v = np.int64(row[w])
            if v < best[w]:
                best[w] = v
                arg[w] = q
    for q in range(SEARCH * SEARCH):
        qi = q // SEARCH
        qj = q % SEARCH
        row = out[q]
        for w in range(n):
            bi = arg[w] // SEARCH
            bj = arg[w] % SEARCH
            near = abs(qi - bi) <= 1 and abs(qj - bj) <= 1
            v = np.int64(row[w])
            if not near and v < second[w]:
                second[w] = v


def match_blocks(prev: np.ndarray, cur: np.ndarray, ys: np.ndarray, xs: np.ndarray,
                 subpixel: bool = False, offsets: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """SAD block matching, D[i, j] of §2(c): per 8x8 block of ``prev`` at (ys, xs), the best
    displacement in ``cur`` over the 16x16 search area.

    Returns (dy, dx, min SAD, second-best SAD outside the 3x3 neighbourhood of the best).
    Ties go to the first displacement in raster order (dy, then dx, from -8). With
    ``subpixel``, dy and dx are refined by an equiangular (V-shaped) line fit through the
    minimum and its two neighbours along each axis. ``offsets`` (n, 2) = (dy, dx) centre each
    block's search area on a predicted displacement (clipped to stay in the image); the
    returned displacements include it.
    """
    if prev.dtype != np.uint8 or cur.dtype != np.uint8 or prev.shape != cur.shape:
        raise ValueError("match_blocks needs two uint8 images of one shape")
    ys = np.ascontiguousarray(ys, dtype=np.int64)
    xs = np.ascontiguousarray(xs, dtype=np.int64)
    h, w = prev.shape
    if (ys.min() < HALF or xs.min() < HALF or ys.max() + BLOCK + SEARCH - HALF - 1 > h
            or xs.max() + BLOCK + SEARCH - HALF - 1 > w):
        raise ValueError("a block's search area leaves the image")
    n = ys.shape[0]
    if offsets is None:
        oy = ox = np.zeros(n, np.int64)
    else:
        oy = np.clip(np.asarray(offsets[:, 0], np.int64), HALF - ys,
                     h - (BLOCK + SEARCH - HALF - 1) - ys)
        ox = np.clip(np.asarray(offsets[:, 1], np.int64), HALF - xs,
                     w - (BLOCK + SEARCH - HALF - 1) - xs)
    out = np.empty((SEARCH * SEARCH, n), np.uint16)
    _sad_surfaces(np.ascontiguousarray(prev), np.ascontiguousarray(cur), ys, xs,
                  np.ascontiguousarray(oy), np.ascontiguousarray(ox), out)
    best = np.empty(n, np.int64)
    second = np.empty(n, np.int64)
    arg = np.empty(n, np.int64)
    _best(out, best, second, arg)
    dy, dx = arg // SEARCH - HALF + oy, arg % SEARCH - HALF + ox
    if subpixel:
        surf = out.reshape(SEARCH, SEARCH, n).astype(np.float32)
        i, j = arg // SEARCH, arg % SEARCH
        return (dy + _vfit(surf, i, j, n, axis=0), dx + _vfit(surf, i, j, n, axis=1), best,
                second)
    return dy, dx, best, second


def _vfit(surf: np.ndarray, i: np.ndarray, j: np.ndarray, n: int, axis: int) -> np.ndarray:
    """Sub-pixel offset of the minimum along one axis from the equiangular line fit
    (SAD grows about linearly away from a textured match); 0 at the search area's edge."""
    w = np.arange(n)
    lo_i, hi_i = (i - 1, i + 1) if axis == 0 else (i, i)
    lo_j, hi_j = (j, j) if axis == 0 else (j - 1, j + 1)
    edge = (np.minimum(lo_i, lo_j) < 0) | (np.maximum(hi_i, hi_j) > SEARCH - 1)
    a = surf[np.clip(lo_i, 0, SEARCH - 1), np.clip(lo_j, 0, SEARCH - 1), w]
    b = surf[i, j, w]
    c = surf[np.clip(hi_i, 0, SEARCH - 1), np.clip(hi_j, 0, SEARCH - 1), w]
    den = 2.0 * (np.maximum(a, c) - b)
    off = np.where(den > 0, (a - c) / np.maximum(den, 1e-9), 0.0)
    return np.where(edge, 0.0, np.clip(off, -0.5, 0.5))

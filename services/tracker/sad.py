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
                  out: np.ndarray) -> None:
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
                reg[a, b, w] = cur[y0 - HALF + a, x0 - HALF + b]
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


def match_blocks(prev: np.ndarray, cur: np.ndarray, ys: np.ndarray, xs: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """SAD block matching, D[i, j] of §2(c): per 8x8 block of ``prev`` at (ys, xs), the best
    displacement in ``cur`` over the 16x16 search area.

    Returns (dy, dx, min SAD, second-best SAD outside the 3x3 neighbourhood of the best).
    Ties go to the first displacement in raster order (dy, then dx, from -8).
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
    out = np.empty((SEARCH * SEARCH, n), np.uint16)
    _sad_surfaces(np.ascontiguousarray(prev), np.ascontiguousarray(cur), ys, xs, out)
    best = np.empty(n, np.int64)
    second = np.empty(n, np.int64)
    arg = np.empty(n, np.int64)
    _best(out, best, second, arg)
    return arg // SEARCH - HALF, arg % SEARCH - HALF, best, second

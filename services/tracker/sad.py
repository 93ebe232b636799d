"""Full-search SAD block matching, the paper's D[i, j] (§2(c)), compiled with numba.

Windows are laid out along the last (contiguous) axis so the inner loop is one long SIMD loop
over windows, which adds a block row's 8 uint8 absolute differences at a time into uint16
(64 * 255 < 65536). That axis is padded with zero windows to a multiple of LANES, so the loop
has no scalar remainder.
"""

from __future__ import annotations

import numba as nb
import numpy as np

BLOCK = 8
SEARCH = 16
HALF = SEARCH // 2  # displacements -HALF .. SEARCH - HALF - 1
LANES = 16  # the window axis is padded to a multiple of this (uint16 lanes of a 256-bit vector)


@nb.njit(cache=True, inline="always")
def _ad(a: np.uint8, b: np.uint8) -> np.uint16:
    return np.uint16(max(a, b) - min(a, b))


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _sad_surfaces(prev: np.ndarray, cur: np.ndarray, ys: np.ndarray, xs: np.ndarray,
                  oy: np.ndarray, ox: np.ndarray, out: np.ndarray) -> None:
    n = ys.shape[0]
    m = (n + LANES - 1) // LANES * LANES  # padded: zero windows beyond n
    ref = np.zeros((BLOCK, BLOCK, m), np.uint8)
    reg = np.zeros((BLOCK + SEARCH - 1, BLOCK + SEARCH - 1, m), np.uint8)
    for w in range(n):
        y0 = ys[w]
        x0 = xs[w]
        for k in range(BLOCK):
            for l in range(BLOCK):
                ref[k, l, w] = prev[y0 + k, x0 + l]
        for a in range(BLOCK + SEARCH - 1):
            for b in range(BLOCK + SEARCH - 1):
                reg[a, b, w] = cur[y0 + oy[w] - HALF + a, x0 + ox[w] - HALF + b]
    s = np.empty(m, np.uint16)
    for i in range(SEARCH):
        for j in range(SEARCH):
            s[:] = 0
            for k in range(BLOCK):  # one block row (8 pixels) per pass over the windows
                r0, r1, r2, r3 = ref[k, 0], ref[k, 1], ref[k, 2], ref[k, 3]
                r4, r5, r6, r7 = ref[k, 4], ref[k, 5], ref[k, 6], ref[k, 7]
                q = reg[i + k]
                q0, q1, q2, q3 = q[j], q[j + 1], q[j + 2], q[j + 3]
                q4, q5, q6, q7 = q[j + 4], q[j + 5], q[j + 6], q[j + 7]
                for w in range(m):
                    s[w] += (_ad(r0[w], q0[w]) + _ad(r1[w], q1[w]) + _ad(r2[w], q2[w])
                             + _ad(r3[w], q3[w]) + _ad(r4[w], q4[w]) + _ad(r5[w], q5[w])
                             + _ad(r6[w], q6[w]) + _ad(r7[w], q7[w]))
            row = out[i * SEARCH + j]
            for w in range(n):
                row[w] = s[w]


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _best(out: np.ndarray, best: np.ndarray, second: np.ndarray, arg: np.ndarray,
          oy: np.ndarray, ox: np.ndarray, dy: np.ndarray, dx: np.ndarray) -> None:
    """Per window: minimum SAD, its index, the minimum outside its 3x3 neighbourhood, and the
    displacement (dy, dx) of the minimum, the search centre (oy, ox) included.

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
    for w in range(n):
        dy[w] = arg[w] // SEARCH - HALF + oy[w]
        dx[w] = arg[w] % SEARCH - HALF + ox[w]


@nb.njit(cache=True, nogil=True)
def _inside(ys: np.ndarray, xs: np.ndarray, h: int, w: int) -> bool:
    """Every block's search area inside an h x w image."""
    if ys.shape[0] != xs.shape[0]:
        return False
    for k in range(ys.shape[0]):
        if (ys[k] < HALF or xs[k] < HALF or ys[k] + BLOCK + SEARCH - HALF - 1 > h
                or xs[k] + BLOCK + SEARCH - HALF - 1 > w):
            return False
    return True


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
    if not _inside(ys, xs, h, w):
        raise ValueError("a block's search area leaves the image")
    n = ys.shape[0]
    if offsets is None:
        oy = ox = np.zeros(n, np.int64)
    else:
        oy = np.ascontiguousarray(np.clip(np.asarray(offsets[:, 0], np.int64), HALF - ys,
                                          h - (BLOCK + SEARCH - HALF - 1) - ys))
        ox = np.ascontiguousarray(np.clip(np.asarray(offsets[:, 1], np.int64), HALF - xs,
                                          w - (BLOCK + SEARCH - HALF - 1) - xs))
    out = np.empty((SEARCH * SEARCH, n), np.uint16)
    _sad_surfaces(np.ascontiguousarray(prev), np.ascontiguousarray(cur), ys, xs, oy, ox, out)
    best, second, arg = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    dy, dx = np.empty(n, np.int64), np.empty(n, np.int64)
    # dy, dx and the bounds check are compiled too: a numpy vector op between two calls made
    # the next call's SAD about a third slower on this (AVX-512) machine
    _best(out, best, second, arg, oy, ox, dy, dx)
    if subpixel:
        fy, fx = np.empty(n), np.empty(n)
        _refine(out, arg, dy, dx, fy, fx)
        return fy, fx, best, second
    return dy, dx, best, second


@nb.njit(cache=True, nogil=True, inline="always")
def _vfit(a: np.float32, b: np.float32, c: np.float32) -> np.float32:
    """Sub-pixel offset of a minimum b between its neighbours a and c, from the equiangular
    line fit (SAD grows about linearly away from a textured match), within +-0.5."""
    den = np.float32(2.0) * (max(a, c) - b)
    if not den > 0:
        return np.float32(0.0)
    return min(max((a - c) / den, np.float32(-0.5)), np.float32(0.5))


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _refine(out: np.ndarray, arg: np.ndarray, dy: np.ndarray, dx: np.ndarray, fy: np.ndarray,
            fx: np.ndarray) -> None:
    """fy, fx: dy, dx refined along each axis by ``_vfit`` through the minimum and its two
    neighbours (float32, as the SAD surface is read); 0 at the search area's edge."""
    for w in range(arg.shape[0]):
        i, j = arg[w] // SEARCH, arg[w] % SEARCH
        b = np.float32(out[arg[w], w])
        oy = ox = np.float32(0.0)
        if 0 < i < SEARCH - 1:
            oy = _vfit(np.float32(out[arg[w] - SEARCH, w]), b,
                       np.float32(out[arg[w] + SEARCH, w]))
        if 0 < j < SEARCH - 1:
            ox = _vfit(np.float32(out[arg[w] - 1, w]), b, np.float32(out[arg[w] + 1, w]))
        fy[w] = np.float64(dy[w]) + np.float64(oy)
        fx[w] = np.float64(dx[w]) + np.float64(ox)


@nb.njit(cache=True, nogil=True, inline="always")
def _pairwise(a: np.ndarray, n: int) -> np.float32:
    """numpy's float32 sum of a[:n] for 8 <= n <= 128 (its pairwise sum: eight running sums,
    added in a tree, then the remainder), so the compiled texture equals ``np.std`` bit for
    bit."""
    r0, r1, r2, r3 = a[0], a[1], a[2], a[3]
    r4, r5, r6, r7 = a[4], a[5], a[6], a[7]
    i = 8
    while i < n - n % 8:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i]
        i += 1
    return np.float32(0.0) + res


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _block_std(img: np.ndarray, ys: np.ndarray, xs: np.ndarray, out: np.ndarray) -> None:
    n = BLOCK * BLOCK
    px = np.empty(n, np.float32)
    sq = np.empty(n, np.float32)
    for w in range(ys.shape[0]):
        for k in range(BLOCK):
            for l in range(BLOCK):
                px[k * BLOCK + l] = np.float32(img[ys[w] + k, xs[w] + l])
        mean = _pairwise(px, n) / np.float32(n)
        for i in range(n):
            d = px[i] - mean
            sq[i] = d * d
        out[w] = np.sqrt(_pairwise(sq, n) / np.float32(n))


def block_std(img: np.ndarray, ys: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """Grey-level standard deviation (float32) of each 8x8 block of ``img`` at (ys, xs), equal
    to numpy's ``std`` of the block."""
    out = np.empty(len(ys), np.float32)
    _block_std(np.ascontiguousarray(img), np.ascontiguousarray(ys, dtype=np.int64),
               np.ascontiguousarray(xs, dtype=np.int64), out)
    return out

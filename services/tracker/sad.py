"""Full-search SAD block matching, the paper's D[i, j] (§2(c)), compiled with numba.

Each 8x8 block is compared with a candidate as one 64-byte vector: the block's rows are laid
end to end once, and for each of the 16 horizontal displacements the search area's 23 rows of
8 pixels from that column are too, so the candidate at (i, j) is 64 consecutive bytes. Their
sum of absolute differences is one vector reduction, which x86 compilers turn into ``psadbw``.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

BLOCK = 8
SEARCH = 16
HALF = SEARCH // 2  # displacements -HALF .. SEARCH - HALF - 1
SPAN = BLOCK + SEARCH - 1  # rows (and columns) of a search area


@intrinsic
def _copy8(typingctx, src, si, dst, di):
    """dst[di:di + 8] = src[si:si + 8] (1-D uint8 arrays) as one unaligned 8-byte move."""
    sig = types.void(src, si, dst, di)

    def codegen(context, builder, sig, args):
        i64p = ir.IntType(64).as_pointer()
        s = context.make_array(sig.args[0])(context, builder, args[0])
        d = context.make_array(sig.args[2])(context, builder, args[2])
        v = builder.load(builder.bitcast(builder.gep(s.data, [args[1]]), i64p), align=1)
        builder.store(v, builder.bitcast(builder.gep(d.data, [args[3]]), i64p), align=1)
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def _sad64(typingctx, a, ai, b, bi):
    """Sum of |a[ai:ai + 64] - b[bi:bi + 64]| (1-D uint8 arrays): one vector reduction of the
    absolute differences, widened to 32 bits (a block's SAD is at most 64 * 255)."""
    sig = types.int64(a, ai, b, bi)

    def codegen(context, builder, sig, args):
        v8, v32 = ir.VectorType(ir.IntType(8), 64), ir.VectorType(ir.IntType(32), 64)

        def load(ary_t, ary, off):
            arr = context.make_array(ary_t)(context, builder, ary)
            return builder.zext(builder.load(builder.bitcast(builder.gep(arr.data, [off]),
                                                             v8.as_pointer()), align=1), v32)
        d = builder.sub(load(sig.args[0], args[0], args[1]), load(sig.args[2], args[2], args[3]))
        zero = ir.Constant(v32, [0] * 64)
        ad = builder.select(builder.icmp_signed("<", d, zero), builder.sub(zero, d), d)
        total = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(32), [v32]),
            "llvm.vector.reduce.add.v64i32")
        return builder.zext(builder.call(total, [ad]), ir.IntType(64))
    return sig, codegen


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _match(prev: np.ndarray, cur: np.ndarray, ys: np.ndarray, xs: np.ndarray, oy: np.ndarray,
           ox: np.ndarray, out: np.ndarray, best: np.ndarray, second: np.ndarray,
           arg: np.ndarray, dy: np.ndarray, dx: np.ndarray) -> None:
    """Per block w of ``prev`` at (ys, xs): out[w, i * SEARCH + j], the SAD against ``cur``'s
    block displaced by (i - HALF + oy[w], j - HALF + ox[w]); its minimum ``best`` (the first in
    raster order), that one's index ``arg`` and displacement (dy, dx), and ``second``, the
    minimum outside its 3x3 neighbourhood. Every search area is inside the images (checked by
    the caller)."""
    ref = np.empty(BLOCK * BLOCK, np.uint8)
    cols = np.empty(SEARCH * SPAN * BLOCK, np.uint8)  # [j][row][8]: column j's 8 pixels per row
    for w in range(ys.shape[0]):
        y0, x0 = ys[w], xs[w]
        for k in range(BLOCK):
            _copy8(prev[y0 + k], x0, ref, k * BLOCK)
        ry, rx = y0 + oy[w] - HALF, x0 + ox[w] - HALF
        for a in range(SPAN):
            row = cur[ry + a]
            for j in range(SEARCH):
                _copy8(row, rx + j, cols, (j * SPAN + a) * BLOCK)
        sw = out[w]
        for i in range(SEARCH):
            for j in range(SEARCH):
                sw[i * SEARCH + j] = _sad64(ref, 0, cols, (j * SPAN + i) * BLOCK)
        low = sw[0]
        for q in range(1, SEARCH * SEARCH):  # a vector min; then its first index
            low = min(low, sw[q])
        at = 0
        while sw[at] != low:
            at += 1
        bi, bj = at // SEARCH, at % SEARCH
        other = np.uint16(0xFFFF)  # above any SAD (64 * 255)
        for i in range(SEARCH):
            if abs(i - bi) > 1:
                for j in range(SEARCH):
                    other = min(other, sw[i * SEARCH + j])
            else:
                for j in range(SEARCH):
                    if abs(j - bj) > 1:
                        other = min(other, sw[i * SEARCH + j])
        best[w], second[w], arg[w] = low, other, at
        dy[w] = bi - HALF + oy[w]
        dx[w] = bj - HALF + ox[w]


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
    out = np.empty((n, SEARCH * SEARCH), np.uint16)
    best, second, arg = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    dy, dx = np.empty(n, np.int64), np.empty(n, np.int64)
    _match(np.ascontiguousarray(prev), np.ascontiguousarray(cur), ys, xs, oy, ox, out, best,
           second, arg, dy, dx)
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
        sw = out[w]
        b = np.float32(sw[arg[w]])
        oy = ox = np.float32(0.0)
        if 0 < i < SEARCH - 1:
            oy = _vfit(np.float32(sw[arg[w] - SEARCH]), b, np.float32(sw[arg[w] + SEARCH]))
        if 0 < j < SEARCH - 1:
            ox = _vfit(np.float32(sw[arg[w] - 1]), b, np.float32(sw[arg[w] + 1]))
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

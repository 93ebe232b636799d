"""Normalised correlation (OpenCV's ``TM_CCOEFF_NORMED``) computed directly, compiled, for the
target routine's small searches: the size fit's masked discs, a few hundred positions each,
where OpenCV's masked matching (several transform-based correlations) costs 2-6 times more;
and the rotations of one size together, unmasked, their window sums shared. One unmasked
template at a time, OpenCV is as quick.

Every sum is an integer: a window's sums of I and I^2 from prefix sums, its products with the
template 16 at a time in 32-bit vector lanes (x86: ``pmaddwd``). So they are the very numbers
that summing in float64 gives, in any order, and the scores are those of float64 sums. Pure.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

# Where the direct sums are the quicker way (measured on a 2-core AMD EPYC with AVX2, against
# OpenCV 4.x; `benchmarks/bench_target.py` times the routine both ways): a masked search of up
# to DIRECT_POSITIONS positions, whatever the template's size (OpenCV's masked matching costs
# several transform-based correlations of the whole window); several unmasked templates of
# one size up to DIRECT_MANY_WORK positions x template pixels (OpenCV's one by one)
DIRECT_POSITIONS = 600
DIRECT_MANY_WORK = 400_000


@nb.njit(cache=True)
def _spread(s: float, ss: float, n: float) -> float:
    return ss - s * s / n  # n times the variance


@nb.njit(cache=True)
def _score(si: float, sii: float, sti: float, st: float, t_var: float, n: float) -> float:
    den = math.sqrt(max(_spread(si, sii, n), 0.0) * t_var)
    return (sti - st * si / n) / den if den > 1e-6 else -1.0


LANES = 16  # int16 products summed per vector step (x86: ``pmaddwd``)
ROWS_PER_SUM = (2**31 - 1) // (255 * 255)  # products a 32-bit lane may hold: 33025


@intrinsic
def _dot_rows(typingctx, a, ai, a_stride, b, bi, b_stride, rows, steps):
    """sum over r < rows of sum(a[ai + r * a_stride:][:n] * b[bi + r * b_stride:][:n]),
    n = 16 * steps, of two 1-D int16 arrays of byte values: 16 products a step, widened to 32
    bits and summed lane by lane, then the lanes together. Exact (integers) while rows * steps
    <= ROWS_PER_SUM, each lane's share."""
    sig = types.int64(a, ai, a_stride, b, bi, b_stride, rows, steps)

    def codegen(context, builder, sig, args):
        v16, v32 = ir.VectorType(ir.IntType(16), LANES), ir.VectorType(ir.IntType(32), LANES)
        pa = context.make_array(sig.args[0])(context, builder, args[0]).data
        pb = context.make_array(sig.args[3])(context, builder, args[3]).data
        acc = cgutils.alloca_once_value(builder, ir.Constant(v32, [0] * LANES))
        with cgutils.for_range(builder, args[6]) as row:
            ra = builder.add(args[1], builder.mul(row.index, args[2]))
            rb = builder.add(args[4], builder.mul(row.index, args[5]))
            with cgutils.for_range(builder, args[7]) as step:
                off = builder.mul(step.index, ir.Constant(step.index.type, LANES))

                def load(ptr, start):
                    at = builder.gep(ptr, [builder.add(start, off)])
                    return builder.sext(builder.load(builder.bitcast(at, v16.as_pointer()),
                                                     align=2), v32)
                prod = builder.mul(load(pa, ra), load(pb, rb))
                builder.store(builder.add(builder.load(acc), prod), acc)
        # the lanes' sum can pass 2^31: add them in 64 bits
        wide = builder.sext(builder.load(acc), ir.VectorType(ir.IntType(64), LANES))
        total = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(64), [wide.type]),
            "llvm.vector.reduce.add.v16i64")
        return builder.call(total, [wide])
    return sig, codegen


@nb.njit(cache=True)
def _padded(image: np.ndarray, cols: int) -> np.ndarray:
    """The image as int16, each row followed by zeros up to ``cols`` columns, laid out flat."""
    h, w = image.shape
    out = np.zeros(h * cols, np.int16)
    for y in range(h):
        for x in range(w):
            out[y * cols + x] = image[y, x]
    return out


@nb.njit(cache=True)
def _row_sums(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Prefix sums along each row of I and I^2: (h, w + 1) int64 each."""
    h, w = image.shape
    s1 = np.zeros((h, w + 1), np.int64)
    s2 = np.zeros((h, w + 1), np.int64)
    for y in range(h):
        a = b = 0
        for x in range(w):
            v = np.int64(image[y, x])
            a += v
            b += v * v
            s1[y, x + 1] = a
            s2[y, x + 1] = b
    return s1, s2


@nb.njit(cache=True)
def _ccoeff_normed(image: np.ndarray, tpl: np.ndarray, mask: np.ndarray) -> np.ndarray:
    th, tw = tpl.shape
    rows, cols = image.shape[0] - th + 1, image.shape[1] - tw + 1
    # the mask's runs of used columns: a window's sums of I and I^2 over a run are differences
    # of row prefix sums; the products with the template are summed over whole rows, the
    # template zero outside the mask and its rows padded with zeros to whole vector steps
    steps = (tw + LANES - 1) // LANES
    tcols = steps * LANES
    runs = np.empty((th * (tw + 1) // 2 + th, 3), np.int64)
    tp = np.zeros(th * tcols, np.int16)
    count, used, st, stt = 0, 0, 0, 0
    for i in range(th):
        j = 0
        while j < tw:
            if not mask[i, j]:
                j += 1
                continue
            start = j
            while j < tw and mask[i, j]:
                v = np.int64(tpl[i, j])
                tp[i * tcols + j] = v
                st += v
                stt += v * v
                j += 1
            runs[count, 0], runs[count, 1], runs[count, 2] = i, start, j
            count += 1
            used += j - start
    n = max(float(used), 1.0)
    t_var = _spread(float(st), float(stt), n)
    s1, s2 = _row_sums(image)
    iw = image.shape[1] + tcols  # a window's row is read up to tcols past its start
    img = _padded(image, iw)
    group = max(ROWS_PER_SUM // steps, 1)  # rows summed in 32-bit lanes at a time
    out = np.empty((rows, cols), np.float32)
    for y in range(rows):
        for x in range(cols):
            # integer sums: the same numbers as summing the products in float64, in any order
            si = sii = sti = 0
            for r in range(count):
                i, a, b = runs[r, 0], runs[r, 1], runs[r, 2]
                si += s1[y + i, x + b] - s1[y + i, x + a]
                sii += s2[y + i, x + b] - s2[y + i, x + a]
            for i0 in range(0, th, group):
                sti += _dot_rows(tp, i0 * tcols, tcols, img, (y + i0) * iw + x, iw,
                                 min(group, th - i0), steps)
            out[y, x] = _score(float(si), float(sii), float(sti), float(st), t_var, n)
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
    steps = (tw + LANES - 1) // LANES
    tcols = steps * LANES
    iw = w + tcols  # a window's row is read up to tcols past its start
    padded = _padded(image, iw)
    group = max(ROWS_PER_SUM // steps, 1)
    out = np.empty((count, rows, cols), np.float32)
    for k in range(count):
        t = tpls[k].astype(np.float64)
        st, stt = t.sum(), (t * t).sum()
        t_var = _spread(st, stt, n)
        tp = _padded(tpls[k], tcols)
        for y in range(rows):
            for x in range(cols):
                sti = 0  # integers: the same number as summing the products in float64
                for i0 in range(0, th, group):
                    sti += _dot_rows(tp, i0 * tcols, tcols, padded, (y + i0) * iw + x, iw,
                                     min(group, th - i0), steps)
                si = box[y + th, x + tw] - box[y, x + tw] - box[y + th, x] + box[y, x]
                sii = box2[y + th, x + tw] - box2[y, x + tw] - box2[y + th, x] + box2[y, x]
                out[k, y, x] = _score(si, sii, float(sti), st, t_var, n)
    return out


def ccoeff_normed_many(image: np.ndarray, tpls: list[np.ndarray] | np.ndarray) -> np.ndarray:
    """(len(tpls), rows, cols): ``ccoeff_normed`` of each of several templates of one size,
    unmasked, over the same image (its window sums computed once); ``tpls`` a list, or
    already stacked (n, h, w)."""
    _check_width(tpls[0].shape[1])
    stacked = tpls if isinstance(tpls, np.ndarray) else np.stack(tpls)
    return _ccoeff_many(np.ascontiguousarray(image, np.uint8),
                        np.ascontiguousarray(stacked, np.uint8))


def _check_width(width: int) -> None:
    if width > LANES * ROWS_PER_SUM:  # a lane would sum more products than 32 bits hold
        raise ValueError(f"template {width} px wide: at most {LANES * ROWS_PER_SUM}")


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
    _check_width(tpl.shape[1])
    return _ccoeff_normed(np.ascontiguousarray(image, np.uint8),
                          np.ascontiguousarray(tpl, np.uint8), np.ascontiguousarray(mask != 0))


def direct(image_shape: tuple[int, ...], tpl_shape: tuple[int, ...]) -> bool:
    """Whether the direct sums are the quicker way for this masked search (few positions)."""
    return _small(image_shape, tpl_shape, DIRECT_POSITIONS * tpl_shape[0] * tpl_shape[1])


def warm_up() -> None:
    """Load the compiled kernels once, so that a service's first frame is as quick as the
    others."""
    tpl = np.arange(64, dtype=np.uint8).reshape(8, 8)
    ccoeff_normed(np.zeros((9, 9), np.uint8), tpl, tpl > 8)
    ccoeff_normed_many(np.zeros((9, 9), np.uint8), [tpl, tpl])

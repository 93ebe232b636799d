"""The camera image's last touches, compiled: the far rows' blend with the blurred floor, and
the lighting gain and sensor noise. Each equals the numpy expression it replaced bit for bit
(float32 blend, float64 gain, int16 noise): ``tests/unit/world_sim/test_core.py`` compares them."""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, nogil=True, boundscheck=False)
def blend_far(img: np.ndarray, blur: np.ndarray, wgt: np.ndarray) -> None:
    """In place, the top ``len(blur)`` rows: ``img * (1 - w) + blur * w + 0.5`` in float32,
    truncated to uint8, with ``w`` the row's weight (``wgt`` (rows, 1) float32)."""
    one, half = np.float32(1.0), np.float32(0.5)
    for r in range(blur.shape[0]):
        w = wgt[r, 0]
        keep = one - w
        row, brow = img[r], blur[r]
        for c in range(row.shape[0]):
            row[c] = np.uint8((np.float32(row[c]) * keep + np.float32(brow[c]) * w) + half)


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _sensor(img: np.ndarray, gain: float, noise: np.ndarray, out: np.ndarray) -> None:
    scaled = gain != 1.0
    noisy = noise.shape[0] > 0
    for r in range(img.shape[0]):
        for c in range(img.shape[1]):
            v = np.int16(img[r, c])
            if scaled:
                v = np.int16(np.float64(v) * gain)
            if noisy:
                v = np.int16(v + noise[r, c])
            out[r, c] = np.uint8(min(max(v, 0), 255))


NO_NOISE = np.zeros((0, 0), np.int16)


def sensor(img: np.ndarray, gain: float, noise: np.ndarray | None) -> np.ndarray:
    """The sensor's image: ``img`` times the lighting ``gain`` (truncated to int16), plus the
    int16 ``noise`` (or none), clipped to 0..255 as uint8."""
    out = np.empty(img.shape, np.uint8)
    _sensor(img, float(gain), NO_NOISE if noise is None else noise, out)
    return out


def warm_up() -> None:
    """Load the compiled kernels once, so that the first frame is as quick as the others."""
    img = np.zeros((2, 2), np.uint8)
    blend_far(img, img[:1].copy(), np.zeros((2, 1), np.float32))
    sensor(img, 1.5, np.zeros((2, 2), np.int16))

"""The image's last touches, compiled (the far rows' blend, the sensor's gain, noise and clip),
against the numpy expressions they replaced."""

import numpy as np

from roboinfant.world_sim import core, exposure
from roboinfant.world_sim.core import Camera


def test_compiled_image_touches_equal_the_numpy_expressions():
    """The far rows' blend and the sensor (gain, noise, clip) equal, bit for bit, the numpy
    expressions they replaced: random images, every weight of the camera, gains around 1."""
    rng = np.random.default_rng(4)
    far = core.far_weights(Camera())
    top = int(np.count_nonzero(far[:, 0] > 0))
    weights = [far, rng.random((240, 1), np.float32), np.zeros((240, 1), np.float32),
               np.ones((240, 1), np.float32)]
    for wgt in weights:
        img = rng.integers(0, 256, (240, 320), dtype=np.uint8)
        blur = rng.integers(0, 256, (top, 320), dtype=np.uint8)
        want = img.copy()
        want[:top] = (img[:top] * (1 - wgt[:top]) + blur * wgt[:top] + 0.5).astype(np.uint8)
        exposure.blend_far(img, blur, wgt)
        assert np.array_equal(img, want)
    bank = np.round(rng.normal(0.0, 40.0, (240, 320))).astype(np.int16)  # reaches both clips
    for gain in (1.0, 0.93, 1.0 + 1e-9, 1.17):
        for noise in (None, bank):
            img = rng.integers(0, 256, (240, 320), dtype=np.uint8)
            out = img.astype(np.int16)
            if gain != 1.0:
                out = (out * gain).astype(np.int16)
            if noise is not None:
                out += noise
            assert np.array_equal(exposure.sensor(img, gain, noise),
                                  np.clip(out, 0, 255).astype(np.uint8))

"""The ball in the image: a textured disc of the asked diameter at the asked centre, clipped at
the image's edges, the same pixels with or without the caller's cache of patches."""

import numpy as np

from roboinfant.world_sim.ball import PATCHES_KEPT, ball_texture, draw_ball


def test_the_ball_is_a_disc_of_its_diameter_at_its_centre():
    tex = ball_texture()
    img = np.zeros((240, 320), np.uint8)
    painted = draw_ball(img, tex, 100.0, 120.0, 40.0)
    ys, xs = np.nonzero(painted)
    assert abs(xs.mean() - 100) < 1 and abs(ys.mean() - 120) < 1
    assert 38 <= xs.max() - xs.min() + 1 <= 41
    assert abs(painted.sum() - np.pi * 20 ** 2) < 0.05 * np.pi * 20 ** 2
    assert (img[painted] > 0).mean() > 0.9 and not img[~painted].any()
    assert draw_ball(img, tex, 100.0, 120.0, 1.0) is None  # too small to paint


def test_clipped_at_the_edge():
    tex = ball_texture()
    edge = draw_ball(np.zeros((240, 320), np.uint8), tex, 0.0, 0.0, 30.0)
    assert 0 < edge.sum() < np.pi * 15 ** 2 / 2  # a quarter shows
    assert draw_ball(np.zeros((240, 320), np.uint8), tex, -100.0, 10.0, 30.0) is None


def test_the_ball_drawn_from_kept_patches_is_the_ball_drawn_afresh():
    tex = ball_texture()
    cache: dict = {}
    for k in range(40):  # sizes that come back, more of them than the cache keeps
        d, u, v = 10.0 + (k * 7) % 23, 40.0 + 6 * k, 120.0 - k
        a, b = np.zeros((240, 320), np.uint8), np.zeros((240, 320), np.uint8)
        pa, pb = draw_ball(a, tex, u, v, d), draw_ball(b, tex, u, v, d, cache)
        assert np.array_equal(a, b) and np.array_equal(pa, pb)
        assert len(cache) <= PATCHES_KEPT

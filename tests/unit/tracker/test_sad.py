"""SAD block matching (§2(c), D[i, j]) against a search written out in numpy: the same best
displacement, its SAD and the second best outside its 3x3 neighbourhood; the first of equal
displacements in raster order; images it cannot search are refused."""

import numpy as np
import pytest

from roboinfant.tracker.sad import BLOCK, HALF, SEARCH, match_blocks


def brute(prev, cur, y, x):
    """Every displacement's SAD of the 8x8 block at (y, x), by numpy."""
    block = prev[y:y + BLOCK, x:x + BLOCK].astype(int)
    d = np.empty((SEARCH, SEARCH), int)
    for i, dy in enumerate(range(-HALF, SEARCH - HALF)):
        for j, dx in enumerate(range(-HALF, SEARCH - HALF)):
            d[i, j] = np.abs(cur[y + dy:y + dy + BLOCK, x + dx:x + dx + BLOCK] - block).sum()
    return d


def test_the_best_and_second_best_are_those_of_the_full_search():
    rng = np.random.default_rng(0)
    prev = rng.integers(0, 256, (80, 90), np.uint8)
    cur = np.roll(prev, (3, -5), axis=(0, 1))
    cur = np.clip(cur.astype(int) + rng.integers(-6, 7, cur.shape), 0, 255).astype(np.uint8)
    ys, xs = np.array([20, 30, 40]), np.array([25, 40, 50])
    dy, dx, best, second = match_blocks(prev, cur, ys, xs)
    for k in range(3):
        d = brute(prev, cur, ys[k], xs[k])
        i, j = np.unravel_index(np.argmin(d), d.shape)  # the first minimum in raster order
        assert (dy[k], dx[k], best[k]) == (i - HALF, j - HALF, d[i, j])
        far = d.copy().astype(float)
        far[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2] = np.inf
        assert second[k] == far.min()
        assert (dy[k], dx[k]) == (3, -5)


def test_what_cannot_be_searched_is_refused():
    img = np.zeros((40, 40), np.uint8)
    with pytest.raises(ValueError, match="two uint8 images of one shape"):
        match_blocks(img, img.astype(np.int16), np.array([16]), np.array([16]))
    with pytest.raises(ValueError, match="leaves the image"):
        match_blocks(img, img, np.array([2]), np.array([16]))

"""tracker-140 and tracker-49: our SAD flow against a loop of OpenCV matchTemplate.

Both see the same windows of the same rendered frames (a frame and its copy shifted by a known
integer offset, so SAD and OpenCV's squared difference have the same unique argmin, asserted).
"""

from __future__ import annotations

import sys

import cv2
import numpy as np

from benchmarks.common import best_time, report
from roboinfant.tracker.core import TrackerConfig, grid
from roboinfant.tracker.sad import BLOCK, HALF, SEARCH, match_blocks
from roboinfant.world_sim.core import World
from roboinfant.world_sim.envs import PRESETS


def opencv_loop(prev: np.ndarray, cur: np.ndarray, ys: np.ndarray, xs: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Baseline: one matchTemplate + minMaxLoc per window."""
    dy = np.empty(len(ys), np.int64)
    dx = np.empty(len(ys), np.int64)
    span = BLOCK + SEARCH - 1
    for w, (y, x) in enumerate(zip(ys, xs, strict=True)):
        tpl = prev[y:y + BLOCK, x:x + BLOCK]
        reg = cur[y - HALF:y - HALF + span, x - HALF:x - HALF + span]
        _, _, loc, _ = cv2.minMaxLoc(cv2.matchTemplate(reg, tpl, cv2.TM_SQDIFF))
        dx[w], dy[w] = loc[0] - HALF, loc[1] - HALF
    return dy, dx


def run(windows: int) -> str:
    world = World(PRESETS["empty"], seed=0)
    prev = world.render()
    cur = np.roll(prev, (3, -2), axis=(0, 1))
    rows, cols = (7, 7) if windows == 49 else (10, 14)
    ys, xs = grid(TrackerConfig(rows=rows, cols=cols), *prev.shape)
    assert len(ys) == windows
    ours_dy, ours_dx, _, _ = match_blocks(prev, cur, ys, xs)
    base_dy, base_dx = opencv_loop(prev, cur, ys, xs)
    assert np.array_equal(ours_dy, base_dy) and np.array_equal(ours_dx, base_dx)
    t_ours = best_time(lambda: match_blocks(prev, cur, ys, xs), number=200)
    t_base = best_time(lambda: opencv_loop(prev, cur, ys, xs), number=100)
    return report(f"tracker-{windows}", t_ours * 1e3, t_base * 1e3, "ms/frame",
                  higher_is_better=False)


def main() -> int:
    run(140)
    run(49)
    return 0


if __name__ == "__main__":
    sys.exit(main())

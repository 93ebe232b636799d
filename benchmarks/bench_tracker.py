"""tracker-140 and tracker-49: our SAD flow against a loop of OpenCV matchTemplate.

Both see the same windows of the same rendered frames (a frame and its copy shifted by a known
integer offset, so SAD and OpenCV's squared difference have the same unique argmin, asserted).
"""

from __future__ import annotations

import sys

import cv2
import numpy as np

from benchmarks.common import REPEATS, best_time, interleaved, report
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
    t_ours, t_base = interleaved(
        lambda: 1e3 * best_time(lambda: match_blocks(prev, cur, ys, xs), repeat=3, number=200),
        lambda: 1e3 * best_time(lambda: opencv_loop(prev, cur, ys, xs), repeat=3, number=100))
    return report(f"tracker-{windows}", t_ours, t_base, "ms/frame",
                  higher_is_better=False)


def run_obstacles() -> tuple[str, str]:
    """tracker-obstacles: one frame of the tracker with detection on (the 7x7 flow, the
    169-window detection match over the 4-frame baseline, the blend, grouping, parallax and
    hold) against a loop of OpenCV matchTemplate over the same 49 + 169 windows; and
    detection-overhead: detection's own work beyond the flow and its match, as a share of its
    match, the three parts timed in the same passes over the same frames."""
    import os
    import tempfile
    import time

    from roboinfant.lab.babble_model import babble_model
    from roboinfant.learner import babyhood
    from roboinfant.tracker import obstacles
    from roboinfant.tracker.core import FlowTracker, empty_flow
    from roboinfant.tracker.obstacles import ObstacleConfig, ObstacleDetector, load_model
    model, centers, shape = babble_model(1500, seed=0)
    path = os.path.join(tempfile.mkdtemp(), "sensorimotor.npz")
    babyhood.save(model, path, centers, shape)
    world = World(PRESETS["youth"], seed=1)
    frames = []
    while len(frames) < 150 and not world.state.collisions:  # drive at the blocker
        frames.append(world.render())
        world.step(4.0, 3.0)
    size = frames[0].shape
    cfg = TrackerConfig()
    c = empty_flow(cfg, *size).centers
    det = ObstacleDetector(ObstacleConfig(), load_model(path, c, size), c, size)
    ft = FlowTracker(cfg)
    spent = {"match": 0.0}
    real_match = obstacles.compute_flow

    def match(*args, **kw):  # the detector's own match, timed where it runs
        t0 = time.perf_counter()
        out = real_match(*args, **kw)
        spent["match"] += time.perf_counter() - t0
        return out

    def one_pass() -> tuple[float, float, float]:
        """ms per frame of (everything, the 7x7 flow, the detection's match) over the drive."""
        det.reset()
        spent["match"] = t_flow = 0.0
        t0 = time.perf_counter()
        for k, img in enumerate(frames):
            t1 = time.perf_counter()
            flow = ft.update(img, 0, k if k else -5)
            t_flow += time.perf_counter() - t1
            det.update(img, flow.vectors, flow.valid, 5 if k else None)
        n = len(frames) / 1e3
        return (time.perf_counter() - t0) / n, t_flow / n, spent["match"] / n

    ys49, xs49 = grid(cfg, *size)
    ys169, xs169 = grid(det.grid_cfg, *size)

    def same_windows() -> None:
        for k in range(1, len(frames)):
            opencv_loop(frames[k - 1], frames[k], ys49, xs49)
            if k >= det.cfg.baseline:
                opencv_loop(frames[k - det.cfg.baseline], frames[k], ys169, xs169)

    obstacles.compute_flow = match
    try:
        one_pass()  # compiled, cached
        t_ours, t_rest, t_match, t_base = [], [], [], []
        for _ in range(REPEATS):  # ours and the baseline alternating, each the best of 3
            passes = [one_pass() for _ in range(3)]
            total, flow, matched = min(passes)
            t_ours.append(total)
            t_rest.append(total - flow - matched)
            t_match.append(matched)
            t_base.append(1e3 * best_time(same_windows, repeat=3, number=1) / len(frames))
    finally:
        obstacles.compute_flow = real_match
    line = report("tracker-obstacles", t_ours, t_base, "ms/frame", higher_is_better=False)
    share = report("detection-overhead", t_rest, t_match, "ms/frame", higher_is_better=False)
    return line, share


def main() -> int:
    run(140)
    run(49)
    run_obstacles()
    return 0


if __name__ == "__main__":
    sys.exit(main())

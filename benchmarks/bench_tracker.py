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
    """tracker-obstacles: one frame of the tracker with detection on (the 7x7 flow plus the
    169-window detection match over the 4-frame baseline, grouping, hold) against the loop of
    OpenCV matchTemplate over 140 windows; and detection's own cost beyond the flow it needs
    (its 169-window match) as a share of that match."""
    import os
    import tempfile

    from roboinfant.lab.inprocess import babble_model
    from roboinfant.learner import babyhood
    from roboinfant.tracker.core import FlowTracker, compute_flow, empty_flow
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
    state = {"k": 0}

    def ours() -> None:
        k = state["k"] = (state["k"] + 1) % len(frames)
        if k == 0:  # the drive starts again: a new episode
            det.reset()
        img = frames[k]
        flow = ft.update(img, 0, state["k"] if k else -5)
        det.update(img, flow.vectors, flow.valid, 5 if k else None)

    for _ in range(10):
        ours()
    expected = sum(f for _, f, _ in list(det.ring)[1:])  # as the detector sums it
    base = det.cfg.baseline
    match_only = lambda: compute_flow(det.grid_cfg, frames[0], frames[base],  # noqa: E731
                                      offsets=np.round(expected[:, ::-1]))
    rows_ys, rows_xs = grid(TrackerConfig(rows=10, cols=14), *size)
    t_ours, t_flow49, t_match, t_base = [], [], [], []
    for _ in range(REPEATS):  # the four timings of each repeat side by side in its minute
        t_ours.append(1e3 * best_time(ours, repeat=3, number=len(frames)))
        t_flow49.append(1e3 * best_time(lambda: compute_flow(cfg, frames[0], frames[1]),
                                        repeat=3, number=100))
        t_match.append(1e3 * best_time(match_only, repeat=3, number=100))
        t_base.append(1e3 * best_time(lambda: opencv_loop(frames[0], frames[1], rows_ys,
                                                          rows_xs), repeat=3, number=50))
    line = report("tracker-obstacles", t_ours, t_base, "ms/frame", higher_is_better=False)
    rest = [max(o - f - m, 1e-6) for o, f, m in zip(t_ours, t_flow49, t_match, strict=True)]
    share = report("detection-overhead", rest, t_match, "ms/frame", higher_is_better=False)
    return line, share


def main() -> int:
    run(140)
    run(49)
    run_obstacles()
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""target-local and target-search: the target tracking routine (§4.2.1) per frame against
OpenCV matchTemplate over all its 33 reference images (3 scales x 11 rotations, masked
normalised correlation) in the same window; each split into its two causes (issue 30's "like
with like"):

- target-kernel: the kernels alone, the same templates at the same resolution and positions:
  our compiled correlation (the size fit's masked discs, the rotations' inner squares all at
  once) against OpenCV's matchTemplate, scores asserted equal;
- target-local-strategy and target-search-strategy: the routine against the exhaustive search
  of the 33 references, both on the routine's own kernels (the pruned, coarse-to-fine,
  half-size search against every reference everywhere).

Frames of a drive at the ball (the ``target`` world). Local: our routine (inner squares at the
current size, then the best rotation, then 3 scales at it) against the 33 masked matches in
the same search window around the last position. Search (the target lost): our half-size
whole-image search and refinement against the 33 masked matches over the whole image at the
true size (the baseline is told the size; ours is not). The found centres are asserted equal
within 1.5 px in every frame.
"""

from __future__ import annotations

import sys
import time

import cv2
import numpy as np

from benchmarks.common import interleaved, report
from roboinfant.tracker import correlation
from roboinfant.tracker.target import TargetConfig, TargetTracker
from roboinfant.world_sim.core import World
from roboinfant.world_sim.envs import PRESETS

TOLERANCE = 1.5  # px


def frames(n: int = 40) -> tuple[list[np.ndarray], tuple[float, float, float, float]]:
    """Frames of a slow turning approach to the ball, and the ball's box in the first."""
    world = World(PRESETS["target"], seed=0)
    world.reset((0.0, 0.0, 0.0), (0.55, 0.05))
    u, v, d, vis = world.target_image()
    assert vis
    box = (u - d / 2, v - d / 2, d, d)
    out = []
    for _ in range(n):
        world.step(2.2, 1.8)
        out.append(world.render())
    return out, box


def exhaustive(tr: TargetTracker, image: np.ndarray, region: tuple[int, int, int, int],
               size: float) -> tuple[float, float, float]:
    """Baseline: every one of the 33 references, masked TM_CCOEFF_NORMED, in ``region``."""
    x0, y0, x1, y1 = region
    sub = image[y0:y1, x0:x1]
    best = (-2.0, 0.0, 0.0)
    for _d, tpl, mask in tr.templates(size):
        th, tw = tpl.shape
        if th > sub.shape[0] or tw > sub.shape[1]:
            continue
        res = cv2.matchTemplate(sub, tpl, cv2.TM_CCOEFF_NORMED, mask=mask)
        res[~np.isfinite(res)] = -1.0
        _, mx, _, loc = cv2.minMaxLoc(res)
        if mx > best[0]:
            best = (mx, x0 + loc[0] + (tw - 1) / 2, y0 + loc[1] + (th - 1) / 2)
    return best


def exhaustive_ours(tr: TargetTracker, image: np.ndarray, region: tuple[int, int, int, int],
                    size: float) -> tuple[float, float, float]:
    """The exhaustive search on the routine's own kernels: every one of the 33 references,
    masked, in ``region``, each matched as the routine matches one (``_best``)."""
    best = (-2.0, 0.0, 0.0)
    for cand in tr.templates(size):
        (corr, x, y, _), _k = tr._best(image, region, [cand], masked=True)
        if corr > best[0]:
            best = (corr, x, y)
    return best


def kernel_work(tr: TargetTracker, cfg: TargetConfig, image: np.ndarray, x: float, y: float,
                size: float) -> tuple[list, np.ndarray, np.ndarray]:
    """One frame's kernel work as the routine does it: the 33 masked discs over the size fit's
    region round (x, y), and the 11 inner squares over the rotation window."""
    h, w = image.shape
    rr = size * 0.5 * max(cfg.scales) + 3
    sub = image[max(int(y - rr), 0):min(int(y + rr) + 1, h),
                max(int(x - rr), 0):min(int(x + rr) + 1, w)]
    discs = [(sub, tpl, mask) for _d, tpl, mask in tr.templates(size)
             if tpl.shape[0] <= sub.shape[0] and tpl.shape[1] <= sub.shape[1]]
    inner, stacked = tr._inner(size)
    k, near = inner[0][1].shape[0], cfg.rotation_window
    x0, y0 = int(round(x - (k - 1) / 2)), int(round(y - (k - 1) / 2))
    win = image[max(y0 - near, 0):y0 + k + near, max(x0 - near, 0):x0 + k + near]
    return discs, win, stacked


def kernels_ours(work: list) -> list:
    """Our compiled correlation on every frame's kernel work."""
    out = []
    for discs, win, stacked in work:
        out.append([correlation.ccoeff_normed(sub, tpl, mask) for sub, tpl, mask in discs])
        out.append(correlation.ccoeff_normed_many(win, stacked))
    return out


def kernels_opencv(work: list) -> list:
    """OpenCV's matchTemplate on the same work, one template at a time."""
    out = []
    for discs, win, stacked in work:
        out.append([cv2.matchTemplate(sub, tpl, cv2.TM_CCOEFF_NORMED, mask=mask)
                    for sub, tpl, mask in discs])
        out.append(np.stack([cv2.matchTemplate(win, t, cv2.TM_CCOEFF_NORMED) for t in stacked]))
    return out


def window(cfg: TargetConfig, x: float, y: float, size: float, image: np.ndarray
           ) -> tuple[int, int, int, int]:
    """The routine's local search window around a last position (x, y) of ``size``."""
    h, w = image.shape
    r = size * (0.5 + cfg.margin)
    return (max(int(x - r), 0), max(int(y - r), 0), min(int(x + r) + 1, w),
            min(int(y + r) + 1, h))


def timed(fn, repeat: int = 3) -> float:
    """Best of ``repeat`` wall times of ``fn()``, seconds."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def per_frame(name: str, ours, baseline, frames: int, repeat: int) -> str:
    """The BENCH line of two passes over ``frames`` frames, in ms a frame: the best of
    ``repeat`` runs each, ours and the baseline interleaved."""
    t_ours, t_base = interleaved(lambda: timed(ours, repeat) / frames * 1e3,
                                 lambda: timed(baseline, repeat) / frames * 1e3)
    return report(name, t_ours, t_base, "ms/frame", higher_is_better=False)


def main() -> int:
    pics, box = frames()
    cfg = TargetConfig()
    tr = TargetTracker(cfg)
    tr.select(pics[0], box)
    states = []  # (x, y, size) before each frame, as the routine had them
    for img in pics:
        states.append((tr.x, tr.y, tr.size))
        seen = tr.update(img)
        assert seen.found, "the routine lost the ball in the benchmark's drive"
        _, bx, by = exhaustive(tr, img, window(cfg, *states[-1], img), states[-1][2])
        assert abs(bx - seen.x) <= TOLERANCE and abs(by - seen.y) <= TOLERANCE, (
            (seen.x, seen.y), (bx, by))

    def ours_local() -> None:
        for img, (x, y, s) in zip(pics, states, strict=True):
            tr.x, tr.y, tr.size, tr.found = x, y, s, True
            tr.update(img)

    def base_local() -> None:
        for img, (x, y, s) in zip(pics, states, strict=True):
            exhaustive(tr, img, window(cfg, x, y, s, img), s)

    per_frame("target-local", ours_local, base_local, len(pics), 2)

    work = [kernel_work(tr, cfg, img, x, y, s) for img, (x, y, s) in zip(pics, states,
                                                                       strict=True)]
    for a, b in zip(kernels_ours(work), kernels_opencv(work), strict=True):
        for ra, rb in zip(a, b, strict=True):
            ok = np.isfinite(rb) & (ra > -1)
            assert np.allclose(ra[ok], rb[ok], atol=2e-3), "the kernels' scores differ"
    per_frame("target-kernel", lambda: kernels_ours(work), lambda: kernels_opencv(work),
              len(pics), 2)

    def base_local_ours() -> None:
        for img, (x, y, s) in zip(pics, states, strict=True):
            exhaustive_ours(tr, img, window(cfg, x, y, s, img), s)

    per_frame("target-local-strategy", ours_local, base_local_ours, len(pics), 2)

    some = list(zip(pics, states, strict=True))[::8]
    for img, (x, y, s) in some:  # lost: the whole image, found where the exhaustive one is
        tr.x, tr.y, tr.size, tr.found = x, y, s, False
        seen = tr.update(img)
        _, bx, by = exhaustive(tr, img, (0, 0, img.shape[1], img.shape[0]), s)
        assert seen.found and abs(bx - seen.x) <= TOLERANCE and abs(by - seen.y) <= TOLERANCE

    def ours_search() -> None:
        for img, (x, y, s) in some:
            tr.x, tr.y, tr.size, tr.found = x, y, s, False
            tr.update(img)

    def base_search() -> None:
        for img, (_x, _y, s) in some:
            exhaustive(tr, img, (0, 0, img.shape[1], img.shape[0]), s)

    per_frame("target-search", ours_search, base_search, len(some), 1)

    def base_search_ours() -> None:
        for img, (_x, _y, s) in some:
            exhaustive_ours(tr, img, (0, 0, img.shape[1], img.shape[0]), s)

    per_frame("target-search-strategy", ours_search, base_search_ours, len(some), 1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The target routine on rendered sequences, checked against the simulator's truth."""

import numpy as np

from roboinfant.motor.core import MotorConfig, wheel_velocities
from roboinfant.tracker.target import TargetConfig, TargetTracker
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World


def test_found_accurate_lost_on_the_right_side_and_found_again():
    w = World(envs.load("target"), seed=0)
    w.reset((0, 0, 0), (0.6, 0.15))
    tr = TargetTracker(TargetConfig())
    u, v, d, _ = w.target_image()
    tr.select(w.render(), (u - d / 2, v - d / 2, d, d))
    mc = MotorConfig()
    errs, lost_sides, refound = [], [], False
    was_lost = False
    # forward, then turn left (the ball leaves on the right), then turn back right
    for a in [0] * 30 + [4] * 60 + [20] * 60:
        w.step(*wheel_velocities(mc, a))
        seen = tr.update(w.render())
        u, v, d, vis = w.target_image()
        if vis:
            assert seen.found, "target in view but not found"
            errs.append((abs(seen.x - u), abs(seen.y - v), abs(seen.size - d)))
            refound |= was_lost
        elif u > 320 + d / 2:  # wholly out on the right
            assert not seen.found
            lost_sides.append(seen.lost_side)
            was_lost = True
    e = np.array(errs)
    assert e[:, :2].max() <= 3.0  # within a few pixels
    # the size refined between the scales (a parabola through three scores): 2.5 px at most
    # and 1.0 px on average here, 1.4 px on average unrefined, 3.3 px at most run backwards
    assert e[:, 2].max() <= 3.0 and e[:, 2].mean() <= 1.2, (e[:, 2].max(), e[:, 2].mean())
    assert lost_sides and set(lost_sides) == {"right"}
    assert refound  # the whole-image search found it again when it came back


def test_coarse_to_fine_rotation_search_finds_what_the_whole_search_finds():
    """The last rotation over the window, then every rotation near its peak, gives the same
    position, size and verdict as every rotation over the whole window, frame by frame,
    through approaches, turns, losses and whole-image searches."""
    mc = MotorConfig()
    frames = 0
    for seed, ball, actions in ((0, (0.6, 0.15), [0] * 30 + [4] * 60 + [20] * 60),
                                (1, (0.5, -0.1), [23] * 40 + [21] * 50 + [3] * 40),
                                (2, (0.7, 0.05), [24] * 120)):
        w = World(envs.load("target"), seed=seed)
        w.reset((0, 0, 0), ball)
        img = w.render()
        u, v, d, _ = w.target_image()
        whole = TargetTracker(TargetConfig(rotation_window=0))
        fine = TargetTracker(TargetConfig())
        for tr in (whole, fine):
            tr.select(img, (u - d / 2, v - d / 2, d, d))
        for a in actions:
            w.step(*wheel_velocities(mc, a))
            img = w.render()
            a_seen, b_seen = whole.update(img), fine.update(img)
            assert (a_seen.found, a_seen.lost_side) == (b_seen.found, b_seen.lost_side)
            if a_seen.found:
                assert (a_seen.x, a_seen.y, a_seen.size) == (b_seen.x, b_seen.y, b_seen.size)
            frames += 1
        assert fine.rotation is not None
    assert frames == 400


def test_the_rotations_best_at_once_is_the_first_best_candidate_by_candidate():
    import cv2

    from roboinfant.tracker import correlation

    rng = np.random.default_rng(4)
    tracker = TargetTracker(TargetConfig())
    for trial in range(30):
        image = rng.integers(0, 256, (60, 70), dtype=np.uint8)
        if trial % 5 == 4:
            image[:] = 90  # flat: every score -1, the first candidate at the first position
        tpls = [rng.integers(0, 256, (19, 19), dtype=np.uint8) for _ in range(11)]
        if trial % 3 == 2:
            tpls[7] = tpls[2].copy()  # a tie between candidates: the first one wins
        cands = [(19.0, t, None) for t in tpls]
        region = (3, 2, 3 + 45, 2 + 40)
        sub = image[2:42, 3:48]
        assert correlation.direct_many(sub.shape, tpls[0].shape)
        want, which = (-2.0, 0.0, 0.0, 0.0), -1
        for k, t in enumerate(tpls):  # one by one, as the loop for other candidates does
            res = correlation.ccoeff_normed_many(sub, [t])[0]
            res[~np.isfinite(res)] = -1.0
            _, mx, _, loc = cv2.minMaxLoc(res)
            if mx > want[0]:
                want, which = (mx, 3 + loc[0] + 9.0, 2 + loc[1] + 9.0, 19.0), k
        stacked = np.stack(tpls)
        for kept in (None, stacked):
            assert tracker._best(image, region, cands, masked=False, stacked=kept) == (
                want, which)


def test_the_kept_templates_and_inner_squares_stay_bounded():
    tracker = TargetTracker(TargetConfig())
    tracker.reference = np.random.default_rng(1).integers(0, 256, (40, 40), dtype=np.uint8)
    for size in range(8, 8 + 3 * TargetTracker.KEPT):  # a ball seen at ever new sizes
        tracker.templates(float(size))
        tracker._inner(float(size))
    assert len(tracker._cache) <= TargetTracker.KEPT
    assert (8 + 3 * TargetTracker.KEPT - 1, "inner") in tracker._cache  # the latest are kept

"""Obstacle candidates by flow difference (§4.3(a)), through pixels, against the renderer."""

import numpy as np
import pytest

from roboinfant.lab.detection_studies import detection_study
from roboinfant.tracker.core import TrackerConfig, empty_flow
from roboinfant.tracker.obstacles import MUS, ExpectedFlow, blend, load_model

SIZE = (240, 320)


def test_detection_precision_and_recall_by_band(sensorimotor_file):
    res = detection_study(sensorimotor_file, list(range(4)), frames=100)
    assert res["flagged"] > 200
    assert res["precision"] >= 0.85
    near, _n = res["bands"]["<0.4 m"]
    assert near >= 0.3  # near obstacles: measured 0.43 (README); far ones barely move


def test_empty_floor_gives_few_candidates(sensorimotor_file):
    res = detection_study(sensorimotor_file, [7, 8], frames=80, env="empty")
    assert res["flagged"] <= 0.01 * 2 * 70 * 169
    assert res["phantom_sightings"] <= 5 and res["sightings"] == 0  # nothing put on the floor


def test_expected_flow_reproduces_the_pmvf(sensorimotor_file):
    centers = empty_flow(TrackerConfig(), *SIZE).centers
    ef = load_model(sensorimotor_file, centers, SIZE)
    with np.load(sensorimotor_file) as z:
        pmvf = z["pmvf"]
    err = np.abs(ef.at(centers.reshape(-1, 2)) - pmvf)
    assert err.mean() < 0.15  # the quadratic holds the floor's field


def test_blend_finds_the_lag():
    old, new = np.zeros((49, 2)), np.ones((49, 2)) * 3
    obs = old + 0.4 * (new - old)
    obs[:10] = 9.0  # an obstacle's windows do not disturb the median
    assert blend(obs, np.ones(49, bool), old, new) == pytest.approx(0.4)


def test_the_compiled_blend_is_numpys_least_median_exactly():
    """The same blend as numpy's median of the squared residuals and its argmin, on random
    fields with ties, rounded flow, few valid windows and a NaN (the first NaN row is chosen)."""
    def numpy_blend(observed, valid, old, new):
        fields = old[None] + MUS[:, None, None] * (new - old)[None]
        r2 = ((fields[:, valid] - observed[None, valid]) ** 2).sum(-1)
        return float(MUS[np.median(r2, axis=1).argmin()])
    rng = np.random.default_rng(0)
    for t in range(3000):
        old, new = rng.normal(0, 2, (49, 2)), rng.normal(0, 2, (49, 2))
        if t % 3 == 0:
            new = old.copy()  # every blend fits the same: the first wins
        obs = old + rng.uniform(0, 1) * (new - old) + rng.normal(0, [0, 0.01, 1][t % 3], (49, 2))
        if t % 7 == 0:
            obs = np.round(obs)
        valid = rng.random(49) < rng.uniform(0.05, 1)
        valid[t % 49] = True
        if t % 101 == 0:
            obs[t % 49, 0] = np.nan
        assert blend(obs, valid, old, new) == numpy_blend(obs, valid, old, new), t


def test_the_compiled_sum_and_mean_are_numpys_pairwise_exactly():
    from roboinfant.tracker.obstacles import _pairwise_mean, _pairwise_sum
    rng = np.random.default_rng(5)
    for n in [*range(1, 300), 511, 512, 513, 1000, 4099]:
        a = rng.normal(0, 1, n) * 10 ** rng.uniform(-4, 4, n)
        assert _pairwise_mean(a) == a.mean() and _pairwise_sum(a) == a.sum(), n


def _detector(model_file):
    from roboinfant.tracker.obstacles import ObstacleConfig, ObstacleDetector
    centers = empty_flow(TrackerConfig(), *SIZE).centers
    return ObstacleDetector(ObstacleConfig(), load_model(model_file, centers, SIZE), centers,
                            SIZE)


def test_the_compiled_grouping_is_the_numpy_grouping_exactly(sensorimotor_file):
    """The same boxes, scores, kept windows and members, bit for bit, as the numpy loop it
    replaced, on random flags (singletons, large regions, ties in area) and points at and past
    the image's edges."""
    import cv2

    def numpy_group(det, flagged, diff, where):
        count, lab = cv2.connectedComponents(
            flagged.reshape(det.cfg.rows, det.cfg.cols).astype(np.uint8), connectivity=8)
        boxes, scores, members = [], [], []
        lab = lab.ravel()
        kept = np.zeros_like(flagged)
        half = det.spacing / 2
        h, w = det.image_size
        for k in range(1, count):
            sel = lab == k
            if sel.sum() < det.cfg.min_windows:
                continue
            kept |= sel
            c = where[sel]
            x0, y0 = np.maximum(c.min(axis=0) - half, 0)
            x1, y1 = np.minimum(c.max(axis=0) + half, [w - 1, h - 1])
            boxes.append([x0, y0, x1 - x0, y1 - y0])
            scores.append(float(diff[sel].mean()))
            members.append(np.flatnonzero(sel))
        order = np.argsort([-b[2] * b[3] for b in boxes]) if boxes else []
        return (np.array([boxes[i] for i in order], np.float32).reshape(-1, 4),
                np.array([scores[i] for i in order], np.float32), kept,
                [members[i] for i in order])

    det = _detector(sensorimotor_file)
    rng = np.random.default_rng(3)
    n = len(det.centers)
    for t in range(2000):
        flagged = rng.random(n) < [0.05, 0.3, 0.7, 1.0][t % 4]
        diff = rng.random(n) * 10 ** rng.uniform(-2, 2)
        moved = rng.normal(0, [0.5, 5, 40][t % 3], (n, 2))
        if t % 5 == 0:
            moved = np.round(moved)  # equal points: ties in area
        where = det.centers + moved
        got, want = det._group(flagged, diff, where), numpy_group(det, flagged, diff, where)
        for a, b in zip(got[:3], want[:3], strict=True):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), t
        assert [m.tolist() for m in got[3]] == [m.tolist() for m in want[3]], t


def test_the_compiled_follow_is_the_numpy_follow_exactly(sensorimotor_file):
    """A held box moved and grown by its blocks as the numpy version moved it, bit for bit:
    few and many blocks, some unmatched (NaN), boxes at and past the image's edges."""
    def numpy_follow(image_size, box, pts, vec):
        ok = np.isfinite(vec[:, 0])
        if not ok.any():
            return None
        x, y, w, h = box
        vec, pts = vec[ok], pts[ok]
        d = np.median(vec, axis=0)
        grow = np.ones(2)
        if len(pts) >= 3:
            rel = pts - pts.mean(axis=0)
            for k in range(2):
                den = float((rel[:, k] ** 2).sum())
                if den > 1.0:
                    grow[k] = 1.0 + float((rel[:, k] * (vec[:, k] - d[k])).sum()) / den
        grow = np.clip(grow, 0.95, 1.08)
        h_img, w_img = image_size
        nw, nh = w * grow[0], h * grow[1]
        nx = x + d[0] - (nw - w) / 2
        ny = y + d[1] - (nh - h) / 2
        x0, y0 = max(nx, 0.0), max(ny, 0.0)
        x1, y1 = min(nx + nw, w_img - 1.0), min(ny + nh, h_img - 1.0)
        if x1 - x0 < 2 or y1 - y0 < 2:
            return None
        return np.array([x0, y0, x1 - x0, y1 - y0])

    det = _detector(sensorimotor_file)
    rng = np.random.default_rng(4)
    seen = set()
    for t in range(3000):
        n = int(rng.integers(1, 40))
        box = np.array([rng.uniform(-20, 330), rng.uniform(-20, 250), rng.uniform(0, 120),
                        rng.uniform(0, 90)])
        pts = box[:2] + rng.random((n, 2)) * box[2:]
        vec = rng.normal(0, [0.3, 3, 30][t % 3], (n, 2))
        if t % 4 == 0:
            vec = np.round(vec)  # ties in the median
        vec[rng.random(n) < [0, 0.3, 1][t % 3 if t % 5 else 2]] = np.nan
        got, want = det._follow(box, pts, vec), numpy_follow(det.image_size, box, pts, vec)
        seen.add(want is None)
        assert (got is None) == (want is None), t
        if got is not None:
            assert got.tobytes() == want.tobytes(), (t, got, want)
    assert seen == {True, False}


def test_bad_model_files_are_named(tmp_path, sensorimotor_file):
    centers = empty_flow(TrackerConfig(), *SIZE).centers
    with pytest.raises(ValueError, match="no such file"):
        load_model(str(tmp_path / "none.npz"), centers, SIZE)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(ValueError, match=r"bad.npz: not a sensorimotor model"):
        load_model(str(bad), centers, SIZE)
    other = empty_flow(TrackerConfig(rows=5, cols=5), *SIZE).centers
    with pytest.raises(ValueError, match="pmvf of shape"):
        load_model(sensorimotor_file, other, SIZE)
    with np.load(sensorimotor_file) as z:
        parts = dict(z)
    parts["centers"] = parts["centers"] + 3.0
    moved = tmp_path / "moved.npz"
    np.savez(moved, **parts)
    with pytest.raises(ValueError, match="another flow grid"):
        load_model(str(moved), centers, SIZE)
    assert isinstance(load_model(sensorimotor_file, centers, SIZE), ExpectedFlow)


def test_a_frame_of_another_size_starts_detection_over(sensorimotor_file):
    det = _detector(sensorimotor_file)
    img = np.random.default_rng(0).integers(0, 255, SIZE, dtype=np.uint8)
    for _ in range(3):
        det.update(img, np.zeros((7, 7, 2)), np.ones((7, 7), bool), 0)
    small = det.update(np.zeros((24, 32), np.uint8), np.zeros((7, 7, 2)),
                       np.zeros((7, 7), bool), 0)
    assert len(small.boxes) == 0 and len(det.ring) == 0
    assert len(det.update(img, np.zeros((7, 7, 2)), np.ones((7, 7), bool), 0).boxes) == 0


def test_a_steep_wide_camera_sees_no_obstacle_on_an_empty_floor(tmp_path_factory):
    """On a camera tilted 46° with a 180 px lens (heavy's), the floor's flow in the image's
    corners is large and the quadratic carried from the 7x7 pmvf strays there; a window whose
    motion is the floor's under the learned camera is floor, so an empty room has next to no
    flagged windows and no sightings (before the floor check: 188 flagged windows and 12
    sightings on these three seeds; with it 2 and 0)."""
    import dataclasses

    from roboinfant.lab.babble_model import babble_model
    from roboinfant.learner import babyhood
    from roboinfant.world_sim import envs
    from roboinfant.world_sim.body import Body
    d = tmp_path_factory.mktemp("steep")
    env = str(d / "steep.toml")
    body = Body(camera_height=0.27, camera_tilt_deg=46.0, focal_px=180.0, motor_lag=0.12)
    open(env, "w").write(envs.to_toml(dataclasses.replace(envs.load("empty"), name="steep",
                                                          body=body)))
    model, centers, shape = babble_model(2500, seed=1, env=env)
    path = str(d / "sensorimotor.npz")
    babyhood.save(model, path, centers, shape)
    res = detection_study(path, [7, 8, 9], frames=150, env=env, actions=(0, 2, 4, 8, 10, 14, 1, 3))
    assert res["phantom_sightings"] <= 2 and res["flagged"] <= 20, res

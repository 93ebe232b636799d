import cv2
import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from roboinfant.tracker import correlation
from roboinfant.tracker.target import TargetConfig, TargetTracker


def _disc(d: int) -> np.ndarray:
    mask = np.zeros((d, d), np.uint8)
    cv2.circle(mask, (d // 2, d // 2), max(d // 2 - 1, 2), 255, -1)
    return mask


def test_masked_correlation_equals_opencv():
    """The direct sums give OpenCV's masked TM_CCOEFF_NORMED, random and real templates."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        d = int(rng.integers(8, 60))
        image = rng.integers(0, 256, (d + int(rng.integers(0, 12)), d + int(rng.integers(0, 12))),
                             dtype=np.uint8)
        tpl = rng.integers(0, 256, (d, d), dtype=np.uint8)
        ours = correlation.ccoeff_normed(image, tpl, _disc(d))
        theirs = cv2.matchTemplate(image, tpl, cv2.TM_CCOEFF_NORMED, mask=_disc(d))
        assert ours.shape == theirs.shape
        assert np.abs(ours - theirs).max() < 1e-5
    # the ball's own references over a frame's window (not contiguous: a view)
    tr = TargetTracker(TargetConfig())
    frame = rng.integers(0, 256, (240, 320), dtype=np.uint8)
    frame[100:150, 140:190] = cv2.resize(np.tile(np.arange(0, 250, 25, np.uint8), (10, 1)),
                                         (50, 50))
    tr.select(frame, (140, 100, 50, 50))
    for _d, tpl, mask in tr.templates(50.0):
        window = frame[96:160, 136:200]
        ours = correlation.ccoeff_normed(window, tpl, mask)
        theirs = cv2.matchTemplate(window, tpl, cv2.TM_CCOEFF_NORMED, mask=mask)
        assert np.abs(ours - theirs).max() < 1e-5
        # where ours peaks is one of OpenCV's best: this patch repeats its rows, so places
        # tie to float32 rounding, which moves with the CPU's vector width
        assert theirs.flat[ours.argmax()] >= theirs.max() - 1e-5


def test_a_flat_window_or_template_scores_minus_one():
    tpl = np.arange(100, dtype=np.uint8).reshape(10, 10)
    flat = np.full((12, 12), 7, np.uint8)
    assert (correlation.ccoeff_normed(flat, tpl, _disc(10)) == -1).all()
    assert (correlation.ccoeff_normed(tpl, np.full((10, 10), 3, np.uint8), _disc(10)) == -1).all()


def test_direct_only_for_small_searches():
    assert correlation.direct((57, 57), (49, 49))  # 81 positions
    assert not correlation.direct((89, 89), (49, 49))  # the whole window: OpenCV
    assert not correlation.direct((40, 40), (49, 49))  # no position at all


def test_many_templates_at_once_equal_opencv_one_by_one():
    """The rotations' unmasked search in one call (window sums from integral images) gives
    OpenCV's TM_CCOEFF_NORMED of each, and the same best position."""
    rng = np.random.default_rng(8)
    for _ in range(10):
        k = int(rng.integers(6, 40))
        image = rng.integers(0, 256, (k + 1 + int(rng.integers(0, 9)),
                                      k + 1 + int(rng.integers(0, 9))), dtype=np.uint8)
        tpls = [rng.integers(0, 256, (k, k), dtype=np.uint8) for _ in range(11)]
        tpls[3][:] = 9  # a flat template scores -1 everywhere (OpenCV: not finite, or 0)
        ours = correlation.ccoeff_normed_many(image[1:, 1:], tpls)  # a view, not contiguous
        for t, got in zip(tpls, ours, strict=True):
            theirs = cv2.matchTemplate(image[1:, 1:], t, cv2.TM_CCOEFF_NORMED)
            if t.std() == 0:
                assert (got == -1).all()
                continue
            assert np.abs(got - theirs).max() < 1e-5
            assert got.argmax() == theirs.argmax()
    assert correlation.direct_many((39, 39), (33, 33))  # the rotation window: 49 positions
    assert not correlation.direct_many((89, 89), (33, 33))  # the whole window: OpenCV


def _float64_scores(image: np.ndarray, tpl: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The scores from float64 sums over every window, in numpy (the reference)."""
    m = (mask != 0).astype(np.float64)
    mt = m * tpl
    n = max(m.sum(), 1.0)
    st, stt = mt.sum(), (mt * mt).sum()
    t_var = stt - st * st / n
    win = sliding_window_view(image.astype(np.float64), tpl.shape)
    si = (win * m).sum(axis=(2, 3))
    sii = (win * win * m).sum(axis=(2, 3))
    sti = (win * mt).sum(axis=(2, 3))
    den = np.sqrt(np.maximum(sii - si * si / n, 0.0) * t_var)
    with np.errstate(divide="ignore", invalid="ignore"):
        score = (sti - st * si / n) / den
    return np.where(den > 1e-6, score, -1.0).astype(np.float32)


def test_the_integer_sums_give_the_float64_sums_scores_exactly():
    """Masks of any shape, templates of any width (not only whole vector steps), flat windows:
    the compiled scores equal those of float64 sums bit for bit, masked and unmasked."""
    rng = np.random.default_rng(11)
    for k in range(60):
        th, tw = int(rng.integers(1, 70)), int(rng.integers(1, 70))
        image = rng.integers(0, 256, (th + int(rng.integers(0, 14)), tw + int(rng.integers(0, 14))),
                             dtype=np.uint8)
        if k % 6 == 0:
            image[: th + 2] = 200  # flat windows at the top
        tpl = rng.integers(0, 256, (th, tw), dtype=np.uint8)
        mask = rng.random((th, tw)) > (0.0 if k % 4 == 0 else 0.4)
        got = correlation.ccoeff_normed(image, tpl, mask)
        assert got.tobytes() == _float64_scores(image, tpl, mask).tobytes()
        tpls = [rng.integers(0, 256, (th, tw), dtype=np.uint8) for _ in range(3)]
        many = correlation.ccoeff_normed_many(image, tpls)
        for t, g in zip(tpls, many, strict=True):
            assert g.tobytes() == _float64_scores(image, t, np.ones_like(t)).tobytes()

import numpy as np
import pytest

from roboinfant.learner import babyhood


def _field(n_windows=49, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-5, 5, (n_windows, 2))


def test_lmeds_resists_20_percent_outliers_much_better_than_the_mean():
    rng = np.random.default_rng(1)
    true = _field()
    errs_l, errs_m = [], []
    for trial in range(5):
        samples = true[None] + rng.normal(0, 0.4, (80, 49, 2))
        bad = rng.random((80, 49)) < 0.2  # 20 % of the windows replaced by random vectors
        samples[bad] = rng.uniform(-8, 7, (int(bad.sum()), 2))
        errs_l.append(np.abs(babyhood.lmeds_mean(samples, seed=trial) - true).mean())
        errs_m.append(np.abs(babyhood.plain_mean(samples) - true).mean())
    assert np.mean(errs_l) < np.mean(errs_m) / 3


def test_pairing_uses_the_command_of_the_previous_frame_and_skips_settling():
    wheel_seq = np.arange(10)
    wheel_act = np.array([3, 3, 3, 3, 3, 7, 7, 7, 7, 7])
    flow_seq = np.arange(10)
    flows = np.zeros((10, 49, 2))
    valid = np.ones((10, 49), bool)
    p = babyhood.pair_flows(flow_seq, flows, valid, wheel_seq, wheel_act, settle=2)
    # flow k pairs with the action for frame k-1, once that action held for 2 more frames
    assert p.actions.tolist() == [3, 3, 3, 7, 7]


def test_svd_of_a_rank_two_world():
    rng = np.random.default_rng(2)
    e = np.linalg.qr(rng.normal(size=(98, 2)))[0].T  # two orthonormal principal motions
    speeds = rng.normal(size=(25, 2))
    pmvf = speeds @ e
    acts = np.repeat(np.arange(25), 6)
    vectors = pmvf[acts].reshape(-1, 49, 2) + rng.normal(0, 0.01, (len(acts), 49, 2))
    p = babyhood.Pairs(vectors=vectors, valid=np.ones((len(acts), 49), bool), actions=acts,
                       velocity=speeds[acts])
    m = babyhood.fit(p)
    assert m.top_energy(2) > 0.999
    assert babyhood.r2_linear(m.coeffs, babyhood.true_speeds(p)[:, 0]) > 0.999
    assert np.allclose(m.coeffs @ m.Vt[:2], m.P, atol=0.05)  # eq. (3) with K = 2


def test_missing_action_is_a_clear_error():
    p = babyhood.Pairs(vectors=np.zeros((3, 49, 2)), valid=np.ones((3, 49), bool),
                       actions=np.array([0, 1, 2]), velocity=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="no settled flow samples for actions"):
        babyhood.fit(p)

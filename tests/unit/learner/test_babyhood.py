import dataclasses

import numpy as np
import pytest

from roboinfant.learner import babyhood
from roboinfant.messages import msgs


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


def _pairs_one_by_one(flow_seq, flows, valid, wheel_seq, wheel_act, truth_seq, truth_vel,
                      settle):
    """pair_flows' rule a frame at a time, with dicts (a frame's last command holds)."""
    act_of = dict(zip(wheel_seq.tolist(), wheel_act.tolist(), strict=True))
    vel_of = dict(zip(truth_seq.tolist(), map(tuple, truth_vel), strict=True))
    keep, acts, vels = [], [], []
    for i, k in enumerate(flow_seq.tolist()):
        a = act_of.get(k - 1)
        if a is None or a < 0 or not valid[i].any():
            continue
        if all(act_of.get(k - 1 - j) == a for j in range(1, settle + 1)):
            keep.append(i)
            acts.append(a)
            vels.append(vel_of.get(k, (np.nan, np.nan)))
    return keep, acts, np.array(vels, float).reshape(-1, 2)


@pytest.mark.parametrize("seed", range(20))
def test_pairing_at_once_is_pairing_frame_by_frame(seed):
    """Gaps, repeated and out-of-order frame numbers, watchdog stops (-1), invalid fields."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 60))
    flow_seq = rng.integers(0, 40, n)
    flows = rng.normal(size=(n, 4, 2))
    valid = rng.random((n, 4)) > 0.3
    wheel_seq = rng.integers(0, 40, int(rng.integers(0, 80)))
    wheel_act = rng.integers(-1, 3, len(wheel_seq))
    truth_seq = rng.integers(0, 40, int(rng.integers(0, 30)))
    truth_vel = rng.normal(size=(len(truth_seq), 2))
    settle = int(rng.integers(0, 4))
    keep, acts, vels = _pairs_one_by_one(flow_seq, flows, valid, wheel_seq, wheel_act,
                                         truth_seq, truth_vel, settle)
    p = babyhood.pair_flows(flow_seq, flows, valid, wheel_seq, wheel_act, truth_seq,
                            truth_vel, settle=settle)
    assert p.actions.tolist() == acts
    assert np.array_equal(p.vectors, flows[keep]) and np.array_equal(p.valid, valid[keep])
    assert np.array_equal(p.velocity, vels, equal_nan=True)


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


def test_non_finite_flows_and_speeds_are_skipped_and_counted(tmp_path):
    """read_pairs checks float arrays for NaN and infinity many messages at once: a bad flow
    or truth message is dropped and counted, and every good one is kept, as decode would."""
    from benchmarks.bench_record import step_messages
    from roboinfant.lab import offline
    from roboinfant.messages import topics
    from roboinfant.recording import record

    def poisoned(path, bad_flow: int | None, bad_truth: int | None, drop: bool = False
                 ) -> None:
        w = record.RecordingWriter(str(path))
        image = np.zeros((24, 32), np.uint8)
        for k in range(160):
            for stream, data in step_messages(k, image):
                if drop and (stream, k) in (("tracker/flow", bad_flow), ("sim/truth", bad_truth)):
                    continue
                if stream == "tracker/flow" and k == bad_flow:
                    m = msgs.decode(data)
                    vectors = m.vectors.copy()
                    vectors[3, 4, 1] = np.nan
                    data = msgs.encode(dataclasses.replace(m, vectors=vectors))
                if stream == "sim/truth" and k == bad_truth:
                    data = msgs.encode(dataclasses.replace(msgs.decode(data),
                                                           velocity=np.array([np.inf, 0.0])))
                w.write(topics.key(stream), data, k * 33_333_333)
        w.close()

    poisoned(tmp_path / "without.mcap", 85, 100, drop=True)
    want, *_, problem = offline.read_pairs(str(tmp_path / "without.mcap"))
    assert problem is None
    poisoned(tmp_path / "bad.mcap", 85, 100)
    pairs, *_, problem = offline.read_pairs(str(tmp_path / "bad.mcap"))
    assert problem == "2 undecodable messages skipped"
    for name in ("vectors", "valid", "actions", "velocity"):  # as if they were never sent
        assert np.array_equal(getattr(pairs, name), getattr(want, name), equal_nan=True)
    poisoned(tmp_path / "good.mcap", None, None)
    assert len(offline.read_pairs(str(tmp_path / "good.mcap"))[0].actions) > len(want.actions)


def test_flows_of_another_grid_are_skipped_and_named(tmp_path):
    """A recording whose tracker changed its flow grid half-way (a restart with other flags)
    fits on the first grid's flows and says how many of the other it skipped, instead of
    failing on arrays of two shapes."""
    from benchmarks.bench_record import step_messages
    from roboinfant.lab import offline
    from roboinfant.messages import topics
    from roboinfant.recording import record

    def recording(path, others: bool) -> None:
        """200 steps; from frame 120 on the flows are 13x13 (``others``) or absent."""
        w = record.RecordingWriter(str(path))
        for k in range(200):
            for stream, data in step_messages(k, np.zeros((24, 32), np.uint8)):
                if stream == "tracker/flow" and k >= 120:
                    if not others:
                        continue
                    data = msgs.encode(dataclasses.replace(
                        msgs.decode(data), vectors=np.zeros((13, 13, 2), np.float32),
                        sad=np.zeros((13, 13), np.int32), valid=np.ones((13, 13), bool),
                        centers=np.zeros((13, 13, 2), np.float32)))
                w.write(topics.key(stream), data, k * 33_333_333)
        w.close()

    recording(tmp_path / "first.mcap", others=False)
    recording(tmp_path / "mixed.mcap", others=True)
    want, *_ = offline.read_pairs(str(tmp_path / "first.mcap"))
    pairs, centers, shape, problem = offline.read_pairs(str(tmp_path / "mixed.mcap"))
    assert shape == (7, 7) and centers.shape == (7, 7, 2)
    assert problem == "80 flow fields of another grid than the first (7x7) skipped"
    assert np.array_equal(pairs.vectors, want.vectors)
    assert np.array_equal(pairs.actions, want.actions)


def _true_floor_flow(centers: np.ndarray) -> np.ndarray:
    """(25, w, 2) the renderer's own floor flow of each action over one frame at steady
    wheels: the true camera's homography and eq. (1) with the true wheels (the test reads the
    truth; the robot never does)."""
    from roboinfant.lab import childhood
    from roboinfant.world_sim.camera import Camera
    from roboinfant.world_sim.physics import TrueParams
    cam, p, dt = Camera(), TrueParams(), 1 / 30
    floor = np.c_[centers, np.ones(len(centers))] @ np.linalg.inv(
        cam.floor_homography(np.zeros(3))).T
    floor = floor[:, :2] / floor[:, 2:]
    out = np.zeros((25, len(centers), 2))
    for a, (wr, wl) in enumerate(childhood.wheel_table()):
        v = p.radius_r / 2 * wr + p.radius_l / 2 * wl
        w = p.radius_r / p.wheel_base * wr - p.radius_l / p.wheel_base * wl
        h = cam.floor_homography(np.array([v * dt * np.cos(w * dt / 2),
                                           v * dt * np.sin(w * dt / 2), w * dt]))
        q = np.c_[floor, np.ones(len(floor))] @ h.T
        out[a] = q[:, :2] / q[:, 2:] - centers
    return out


def test_each_actions_pmvf_matches_the_renderers_true_floor_flow(sensorimotor_file):
    """The fit of 3000 wandering frames against the truth: each moving action's averaged pmvf
    within 6.4 % (median over the windows) of the true floor flow. Leaving out the motor-lag
    settling gives 7.7 % here, the fit 5.1 %."""
    with np.load(sensorimotor_file) as z:
        pmvf, centers = z["pmvf"], z["centers"].reshape(-1, 2)
    true = _true_floor_flow(centers)
    scale = np.linalg.norm(true, axis=2).mean(axis=1)
    moving = scale > 0.3
    rel = np.median(np.linalg.norm(pmvf - true, axis=2), axis=1) / np.maximum(scale, 1e-9)
    assert np.median(rel[moving]) <= 0.064 and rel[moving].max() <= 0.2


def test_the_fit_holds_against_outliers_where_a_plain_mean_fails():
    """Pairs made from the true floor flow with noise, a third of the windows replaced by
    garbage (small obstacles, mismatches): the fit's pmvfs stay near the truth, a plain mean's
    do not."""
    rng = np.random.default_rng(7)
    cx, cy = np.meshgrid(np.linspace(30, 290, 7), np.linspace(30, 210, 7))
    centers = np.c_[cx.ravel(), cy.ravel()]
    true = _true_floor_flow(centers)
    acts = np.repeat(np.arange(25), 40)
    vec = true[acts] + rng.normal(0, 0.2, (len(acts), 49, 2))
    bad = rng.random((len(acts), 49)) < 0.33
    vec[bad] = rng.uniform(-8, 8, (int(bad.sum()), 2))
    pairs = babyhood.Pairs(vectors=vec, valid=np.ones((len(acts), 49), bool), actions=acts,
                           velocity=np.full((len(acts), 2), np.nan))
    robust = babyhood.fit(pairs).pmvf
    plain = babyhood.fit(pairs, robust=False).pmvf
    err = lambda p: float(np.median(np.linalg.norm(p - true, axis=2)))  # noqa: E731
    assert err(robust) < 0.3 and err(plain) > 3 * err(robust)


def _babble_pairs(env: str, frames: int = 2500):
    """In-process babbling in ``env``: (pairs, the true lag share per frame)."""
    from roboinfant.learner.babble import Babbler
    from roboinfant.motor.core import MotorConfig, wheel_velocities
    from roboinfant.tracker.core import FlowTracker, TrackerConfig
    from roboinfant.world_sim import envs
    from roboinfant.world_sim.core import World
    from roboinfant.world_sim.physics import lag_gain
    world = World(envs.load(env), seed=0)
    tracker, babbler, motor = FlowTracker(TrackerConfig()), Babbler(hold=15, seed=0), MotorConfig()
    vecs, valid, acts = [], [], []
    for k in range(frames):
        flow = tracker.update(world.render(), 0, k)
        vecs.append(flow.vectors.reshape(-1, 2))
        valid.append(flow.valid.reshape(-1))
        acts.append(babbler.next_action())
        world.step(*wheel_velocities(motor, acts[-1]))
    seq = np.arange(frames)
    pairs = babyhood.pair_flows(seq, np.array(vecs), np.array(valid), seq, np.array(acts))
    return pairs, lag_gain(world.params, world.dt)


@pytest.mark.parametrize("lag", [None, 0.1])
def test_babyhood_learns_the_wheels_lag_on_two_bodies(tmp_path, lag):
    """The lag, learned from the first frame after each change of action, within 5 % of the
    body's (today's 60 ms, and a slower 100 ms motor on other wheels), and saved with the
    model."""
    env = "empty"
    if lag is not None:
        env = str(tmp_path / "body.toml")
        open(env, "w").write(f'name = "slow"\n[body]\nmotor_lag = {lag}\nradius_right = 0.034\n')
    pairs, truth = _babble_pairs(env)
    model = babyhood.fit(pairs)
    learned = babyhood.learn_lag(pairs, model)
    assert abs(learned - truth) <= 0.05 * truth, (learned, truth)
    assert len(pairs.changed[0]) > 100
    babyhood.save(model, str(tmp_path / "m.npz"), np.zeros((49, 2)), (7, 7), learned)
    with np.load(tmp_path / "m.npz") as z:
        assert float(z["lag_gain"]) == learned

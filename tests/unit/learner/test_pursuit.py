import numpy as np
import pytest

from roboinfant import curriculum
from roboinfant.lab import childhood, pursuit_training
from roboinfant.learner import policy_file, pursuit
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.world_sim.geometric import GeometricWorld

CFG = PursuitConfig()


def test_2300_states():
    assert pursuit.N_STATES == 2300 == 92 * 25
    rng = np.random.default_rng(0)
    n = 20000
    found, prev = rng.random(n) < 0.8, rng.random(n) < 0.8
    x, px = rng.uniform(0, 320, n), rng.uniform(0, 320, n)
    size, ps = rng.uniform(25, 80, n), rng.uniform(25, 80, n)
    sit = pursuit.situation(CFG, found, x, size, prev, px, ps, rng.uniform(0, 320, n))
    assert sit.min() >= 0 and sit.max() == 91 and len(np.unique(sit)) == 92
    s = pursuit.state_index(sit, rng.integers(0, 25, n))
    assert s.max() < 2300


def test_situations_by_hand():
    one = lambda v: np.array([v])  # noqa: E731
    # centre, large, approaching (enlarging), no sideways move
    sit = pursuit.situation(CFG, one(True), one(160.0), one(60.0), one(True), one(160.5),
                            one(55.0), one(160.0))
    assert sit[0] == (1 * 3 + 2) * 10 + (1 * 3 + 0)
    # just appeared on the left, small
    sit = pursuit.situation(CFG, one(True), one(20.0), one(30.0), one(False), one(0.0),
                            one(0.0), one(160.0))
    assert sit[0] == (0 * 3 + 0) * 10 + 9
    # lost, last seen on the right
    sit = pursuit.situation(CFG, one(False), one(0.0), one(0.0), one(True), one(300.0),
                            one(40.0), one(300.0))
    assert sit[0] == pursuit.LOST_RIGHT


def test_eq6_update():
    q = np.zeros((pursuit.N_STATES, 25))
    q[7] = [0.0] * 24 + [0.5]
    pursuit.q_update(q, np.array([3]), np.array([2]), np.array([0.0]), np.array([7]),
                     np.array([False]), alpha=0.5, gamma=0.9)
    assert q[3, 2] == pytest.approx(0.5 * 0.9 * 0.5)
    pursuit.q_update(q, np.array([3]), np.array([2]), np.array([1.0]), np.array([7]),
                     np.array([True]), alpha=0.5, gamma=0.9)
    assert q[3, 2] == pytest.approx(0.5 * 0.225 + 0.5 * 1.0)  # terminal: no bootstrap


def test_lem_moves_on_when_success_is_high():
    s = curriculum.LemSchedule(levels=3, advance=0.8, window=10)
    for _ in range(10):
        s.record(True)
    assert s.level == 1
    for _ in range(10):
        s.record(False)
    assert s.level == 1
    (lo, hi), b = curriculum.start_ranges(0, 5)
    assert hi - lo < 0.1 and b < 0.1  # easy: near and centred
    assert curriculum.start_ranges(4, 5) == (curriculum.HARD_DISTANCE, curriculum.HARD_BEARING)


@pytest.fixture(scope="module")
def trained():
    cfg = PursuitConfig(seed=0)
    q, curve, secs = pursuit_training.timed_train(cfg, childhood.geometric_maker(cfg))
    return q, cfg, curve, secs


def test_training_reaches_90_percent_within_its_budget(trained):
    q, cfg, curve, _ = trained
    assert curve.steps_to(0.9) is not None and curve.steps_to(0.9) <= cfg.total_steps
    ours = childhood.evaluate(q, cfg, 100, pixels=False, env="target", seed=100)
    rnd = childhood.evaluate(None, cfg, 100, pixels=False, env="target", seed=100)
    assert ours[0] >= 0.9 and rnd[0] < 0.2
    assert ours[1] <= cfg.max_steps


def test_pixels_pipeline_pursuit(trained):
    q, cfg, _, _ = trained
    success, _steps = childhood.evaluate(q, cfg, 12, pixels=True, env="target", seed=100)
    assert success >= 0.9


def test_policy_file_round_trip_and_errors(trained, tmp_path):
    q, cfg, curve, _ = trained
    p = tmp_path / "p.npz"
    policy_file.save_policy(str(p), q, cfg, curve)
    q2, cfg2 = policy_file.load_policy(str(p))
    assert np.array_equal(q, q2) and cfg2 == cfg
    (tmp_path / "bad.npz").write_bytes(b"nope")
    with pytest.raises(ValueError, match="not a pursuit policy"):
        policy_file.load_policy(str(tmp_path / "bad.npz"))
    with pytest.raises(ValueError, match="no such policy file"):
        policy_file.load_policy(str(tmp_path / "none.npz"))


def test_geometric_world_contact_and_view():
    gw = GeometricWorld(2, childhood.wheel_table())
    gw.reset(np.arange(2), np.array([0.5, 0.5]), np.array([0.0, 2.0]))
    obs = gw.observe()
    assert obs.found.tolist() == [True, False]  # ahead is in view, behind-left is not
    for _ in range(200):
        gw.step(np.array([0, 0]))  # both wheels quick forward
        if gw.touching()[0]:
            break
    assert gw.touching()[0]


def test_moving_target():
    cfg = PursuitConfig(seed=1, target_motion="circle")
    q, _curve = pursuit_training.train(cfg, childhood.geometric_maker(cfg, env="moving-target"))
    success, _ = childhood.evaluate(q, cfg, 100, pixels=False, env="moving-target", seed=100)
    assert success >= 0.8


def test_q_update_of_a_batch_equals_one_update_after_another():
    """Eq. (6) over a batch with repeated (s, a) pairs: the same table as updating in order."""
    rng = np.random.default_rng(1)
    for _ in range(50):
        n = int(rng.integers(1, 80))
        q = rng.random((40, 25))
        want = q.copy()
        s, a = rng.integers(0, 5, n), rng.integers(0, 3, n)  # few pairs: many repeats
        r, s2, term = rng.random(n), rng.integers(0, 40, n), rng.random(n) < 0.3
        target = r + 0.9 * np.where(term, 0.0, q[s2].max(axis=1))
        for i in range(n):
            want[s[i], a[i]] = 0.9 * want[s[i], a[i]] + 0.1 * target[i]
        pursuit.q_update(q, s, a, r, s2, term, 0.1, 0.9)
        assert np.array_equal(q, want)


@pytest.mark.parametrize("env, envs, window, in_view, noise", [
    ("target", 64, 20, True, 1.0),  # LEM moves through its levels in this budget
    ("moving-target", 64, 20, True, 1.0),  # the ball circling
    ("target", 1, 5, False, 0.0),  # one world; starts out of view; no tracker noise
])
def test_compiled_training_equals_the_loop_in_python(monkeypatch, env, envs, window, in_view,
                                                     noise):
    """The compiled chunks and evaluations (``pursuit_compiled``) replace ``train``'s Python
    loops: the same draws from the same generators give the same table, visits and curve (the
    evaluations' greedy success), bit for bit."""
    from roboinfant.lab import pursuit_compiled
    chunks, evaluations = [], []
    real_run, real_evaluate = pursuit_compiled.Trainer.run, pursuit_compiled.Trainer.evaluate

    def counted(self, *a):
        chunks.append(a[-1])
        return real_run(self, *a)

    def counted_evaluation(self, *a):
        evaluations.append(a[-1])
        return real_evaluate(self, *a)

    monkeypatch.setattr(pursuit_compiled.Trainer, "run", counted)
    monkeypatch.setattr(pursuit_compiled.Trainer, "evaluate", counted_evaluation)
    cfg = PursuitConfig(envs=envs, total_steps=60_000, eval_every=20_000, eval_episodes=40,
                        lem_window=window, in_view=in_view, noise_px=noise, seed=3)
    out = {}
    for compiled in (True, False):
        c = PursuitConfig(**{**cfg.__dict__, "compiled": compiled})
        visits = np.zeros((pursuit.N_STATES, 25), np.int64)
        q, curve = pursuit_training.train(c, childhood.geometric_maker(c, env), visits=visits)
        out[compiled] = q, visits, curve
        assert len(chunks) == 3, "one compiled chunk per evaluation, none without --compiled"
        assert len(evaluations) == 4, "every evaluation compiled, none without --compiled"
    (qc, vc, cc), (qp, vp, cp) = out[True], out[False]
    assert vc.sum() > 0 and np.abs(qc).sum() > 0
    assert np.array_equal(qc, qp) and np.array_equal(vc, vp)
    assert (cc.steps, cc.success, cc.levels) == (cp.steps, cp.success, cp.levels)
    if window == 20:
        assert cc.levels[-1] > 0  # the schedule advanced inside the chunks


def test_worlds_with_obstacles_train_in_python():
    from roboinfant.lab import avoid_training, pursuit_compiled
    from roboinfant.world_sim.envs import Obstacle
    cfg = PursuitConfig(envs=4)
    world = childhood.geometric_maker(cfg)(4)
    assert pursuit_compiled.suited(cfg, world, childhood.geometric_maker(cfg))
    assert not pursuit_compiled.suited(PursuitConfig(envs=4, compiled=False), world,
                                       childhood.geometric_maker(cfg))
    world.place(0, (0.5, 0.0), (Obstacle(0.3, 0.1, 0.05, 0.2),))
    assert not pursuit_compiled.suited(cfg, world, childhood.geometric_maker(cfg))
    task = avoid_training.ObstacleTask(GeometricWorld(4, childhood.wheel_table()))
    assert not pursuit_compiled.suited(cfg, task, lambda n: task)  # obstacle tracking's


def test_cached_kernels_are_dropped_when_a_module_they_build_on_changes(monkeypatch,
                                                                         tmp_path):
    """numba's cache checks a kernel's own file only; the compiled trainer's kernels hold
    physics' and pursuit's code too, so a change there must drop them."""
    import types

    import numba

    from roboinfant.lab import pursuit_compiled
    flushed = []
    kernels = [f for f in vars(pursuit_compiled).values()
               if isinstance(f, numba.core.registry.CPUDispatcher)]
    assert pursuit_compiled.chunk in kernels and pursuit_compiled.episodes in kernels
    for f in kernels:  # counted, not done: the real cache stays as it is
        monkeypatch.setattr(f._cache, "flush", lambda f=f: flushed.append(f))
    source = tmp_path / "physics.py"
    source.write_text("x = 1\n")
    monkeypatch.setattr(pursuit_compiled, "_BUILDS_ON", (types.SimpleNamespace(
        __file__=str(source)),))
    stamps = tmp_path / "cache"
    stamps.mkdir()
    assert pursuit_compiled.forget_stale_kernels(str(stamps))  # never stamped
    assert len(flushed) == len(kernels)
    assert not pursuit_compiled.forget_stale_kernels(str(stamps))  # unchanged
    assert len(flushed) == len(kernels)
    source.write_text("x = 2\n")
    assert pursuit_compiled.forget_stale_kernels(str(stamps))  # changed
    assert len(flushed) == 2 * len(kernels)

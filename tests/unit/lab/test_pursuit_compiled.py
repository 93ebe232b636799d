"""The compiled trainer (``pursuit_compiled``): the same table, visits and curve as the loop in
Python, bit for bit; worlds it does not suit train in Python; stale cached kernels are dropped."""

import numpy as np
import pytest

from roboinfant.lab import childhood, pursuit_training
from roboinfant.learner import pursuit
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.world_sim.geometric import GeometricWorld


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

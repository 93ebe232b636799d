"""Pursuit trained in the geometric world (§4.2): 90 % within its budget, through pixels too,
and after a moving ball."""

import pytest

from roboinfant.lab import childhood, pursuit_training
from roboinfant.learner.pursuit import PursuitConfig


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


def test_moving_target():
    cfg = PursuitConfig(seed=1, target_motion="circle")
    q, _curve = pursuit_training.train(cfg, childhood.geometric_maker(cfg, env="moving-target"))
    success, _ = childhood.evaluate(q, cfg, 100, pixels=False, env="moving-target", seed=100)
    assert success >= 0.8

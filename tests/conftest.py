"""Files that several tests need, made once per session through the real cores."""

import pytest


@pytest.fixture(scope="session")
def sensorimotor_file(tmp_path_factory):
    """A babyhood model (sensorimotor.npz) from 3000 frames of in-process wandering."""
    from roboinfant.lab.inprocess import babble_model
    from roboinfant.learner import babyhood
    model, centers, shape = babble_model(3000, seed=0)
    path = str(tmp_path_factory.mktemp("babyhood") / "sensorimotor.npz")
    babyhood.save(model, path, centers, shape)
    return path


@pytest.fixture(scope="session")
def youth_policy_file(tmp_path_factory, sensorimotor_file):
    """A youth policy: pursuit and obstacle tracking trained briefly in the geometric world."""
    import numpy as np

    from roboinfant import egomotion
    from roboinfant.lab import avoid_training, childhood, pursuit_training
    from roboinfant.learner import avoid, pursuit, youth
    from roboinfant.world_sim.geometric import GeometricWorld
    pcfg = pursuit.PursuitConfig(seed=0, total_steps=1_500_000)
    qp, _ = pursuit_training.train(pcfg, childhood.geometric_maker(pcfg))
    tcfg = avoid.tracking_config(total_steps=400_000, eval_every=200_000)
    table = childhood.wheel_table()
    visits = np.zeros((pursuit.N_STATES, 25), np.int64)
    qt, _ = pursuit_training.train(tcfg, lambda n: avoid_training.ObstacleTask(
        GeometricWorld(n, table, noise_px=tcfg.noise_px, seed=n), seed=n), visits=visits)
    with np.load(sensorimotor_file) as z:
        coeffs = z["coeffs"]
    path = str(tmp_path_factory.mktemp("youth") / "youth.npz")
    youth.save(path, youth.YouthPolicy.build(qp, pcfg, qt, tcfg, coeffs, youth.YouthConfig(),
                                             visits, egomotion.from_model(sensorimotor_file)))
    return path

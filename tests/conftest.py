"""Files that several tests need, made once per run through the real cores (once in all, also
when pytest-xdist runs the suite in several workers: the first worker makes a file, under a lock,
and the others read it)."""

import fcntl
import os
from collections.abc import Callable

import pytest


def made_once(tmp_path_factory, name: str, make: Callable[[str], None]) -> str:
    """The path of ``name``, shared by every worker of this run; ``make(path)`` writes it the
    first time."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the run's directory, above each worker's own
    path = root / "shared" / name
    path.parent.mkdir(exist_ok=True)
    with open(str(path) + ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not path.is_file():
            part = str(path) + ".part.npz"
            make(part)
            os.replace(part, path)
    return str(path)


@pytest.fixture(scope="session")
def sensorimotor_file(tmp_path_factory):
    """A babyhood model (sensorimotor.npz) from 3000 frames of in-process wandering."""
    def make(path: str) -> None:
        from roboinfant.lab.babble_model import babble_model
        from roboinfant.learner import babyhood
        model, centers, shape = babble_model(3000, seed=0)
        babyhood.save(model, path, centers, shape)
    return made_once(tmp_path_factory, "sensorimotor.npz", make)


@pytest.fixture(scope="session")
def youth_policy_file(tmp_path_factory, sensorimotor_file):
    """A youth policy: pursuit and obstacle tracking trained briefly in the geometric world,
    moving as the babyhood model says the robot moves (as the bring-up trains them)."""
    def make(path: str) -> None:
        import numpy as np

        from roboinfant.lab import avoid_training, childhood, pursuit_training, self_model
        from roboinfant.learner import avoid, pursuit, youth
        from roboinfant.science import egomotion
        body = self_model.of_model(sensorimotor_file)
        pcfg = pursuit.PursuitConfig(seed=0, total_steps=1_500_000)
        qp, _ = pursuit_training.train(pcfg, childhood.geometric_maker(pcfg, body=body))
        tcfg = avoid.tracking_config(total_steps=400_000, eval_every=200_000)
        visits = np.zeros((pursuit.N_STATES, 25), np.int64)
        qt, _ = pursuit_training.train(tcfg, lambda n: avoid_training.ObstacleTask(
            body.world(n, noise_px=tcfg.noise_px, seed=n), seed=n), visits=visits)
        with np.load(sensorimotor_file) as z:
            coeffs = z["coeffs"]
        youth.save(path, youth.YouthPolicy.build(qp, pcfg, qt, tcfg, coeffs, youth.YouthConfig(),
                                                 visits, egomotion.from_model(sensorimotor_file)))
    return made_once(tmp_path_factory, "youth.npz", make)


@pytest.fixture
def added_services():
    """What a test adds from users' modules (user_services.add) is taken out of the tables
    again after it, and the environment's word of it too."""
    from roboinfant.runtime import user_services
    before, env = set(user_services.ADDED), os.environ.get(user_services.ENV)
    yield user_services
    for name in set(user_services.ADDED) - before:
        user_services.forget(name)
    if env is None:
        os.environ.pop(user_services.ENV, None)
    else:
        os.environ[user_services.ENV] = env

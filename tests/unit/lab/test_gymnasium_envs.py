"""The Gymnasium environments: the API checker, seeded determinism, and the same returns as the
project's own evaluation on the same starts."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import roboinfant.lab.gymnasium_envs  # noqa: F401  (registers the environments)
from roboinfant.lab import childhood, pursuit_training
from roboinfant.learner import pursuit
from roboinfant.learner.pursuit import PursuitConfig

IDS = ["RoboInfant/Pursuit-v0", "RoboInfant/PursuitPixels-v0", "RoboInfant/Youth-v0",
       "RoboInfant/YouthMoving-v0", "RoboInfant/YouthPassing-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def rollout(env_id: str, seed: int, steps: int = 30) -> list:
    env = gym.make(env_id)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(99)
    out = [np.asarray(obs).copy(), info]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(int(rng.integers(25)))
        out.append((np.asarray(obs).copy(), r, term, trunc))
        if term or trunc:
            break
    env.close()
    return out


def same(a: list, b: list) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b, strict=True):
        if isinstance(x, tuple):
            if not (np.array_equal(x[0], y[0]) and x[1:] == y[1:]):
                return False
        elif isinstance(x, dict):
            if x != y:
                return False
        elif not np.array_equal(x, y):
            return False
    return True


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_determinism(env_id):
    assert same(rollout(env_id, 3), rollout(env_id, 3))
    assert not same(rollout(env_id, 3), rollout(env_id, 4))


def test_plain_loop_over_the_env_equals_the_trainers_evaluation():
    cfg = PursuitConfig(total_steps=300_000, eval_every=100_000, seed=2)
    make = childhood.geometric_maker(cfg, "target", noise=0.0)
    q, _ = pursuit_training.train(cfg, childhood.geometric_maker(cfg, "target", seed=2))
    env = gym.make("RoboInfant/Pursuit-v0")
    starts, ours = [], []
    for seed in range(12):
        s, info = env.reset(seed=seed)
        starts.append((info["distance"], info["bearing"]))
        ret, frames = 0.0, 0
        while True:
            s, r, term, trunc, info = env.step(int(np.argmax(q[s])))
            ret += r
            if term or trunc:
                frames = info["frames"]
                break
        ours.append((ret, frames))
    env.close()
    d, b = (np.array(v) for v in zip(*starts, strict=True))
    succ, steps = pursuit.run_episodes(cfg, make, lambda st, _r: q[st].argmax(axis=1), d, b, 0)
    assert [r for r, _ in ours] == [float(x) for x in succ]
    assert [f for _, f in ours] == [int(x) for x in steps]
    assert 0 < sum(r for r, _ in ours)  # the policy reaches the ball sometimes


def test_vector_form_autoresets_on_the_next_step():
    v = gym.make_vec("RoboInfant/Pursuit-v0", num_envs=6, vectorization_mode="vector_entry_point")
    obs, _ = v.reset(seed=5)
    assert obs.shape == (6,) and v.single_action_space.n == 25
    ended = np.zeros(6, bool)
    rng = np.random.default_rng(0)
    for _ in range(200):
        obs, r, term, trunc, info = v.step(rng.integers(0, 25, 6))
        assert ((r == 1.0) == term).all() and not (term & trunc).any()
        assert not (ended & (term | trunc)).any()  # a reset step ends nothing
        assert all(0 <= o < 2300 for o in obs)
        ended = term | trunc
    v.close()


@pytest.mark.parametrize("env_id", ["RoboInfant/Pursuit-v0", "RoboInfant/PursuitPixels-v0",
                                    "RoboInfant/Youth-v0"])
def test_a_bad_action_is_refused_by_name_not_wrapped(env_id):
    env = gym.make(env_id).unwrapped  # past Gymnasium's checker: the env's own guard
    env.reset(seed=0)
    for bad in (-1, 25, 2.5, float("nan"), "3", None, 10**30):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    assert env.step(np.int64(24))[1] in (0.0, 1.0) and env.step(3.0)[1] in (0.0, 1.0)
    env.close()


def test_bad_starts_and_batches_are_refused():
    env = gym.make("RoboInfant/Pursuit-v0").unwrapped
    for options in ({"distance": float("nan")}, {"distance": -1.0},
                    {"distance": 0.5, "bearing": float("inf")}):
        with pytest.raises(ValueError, match="distance"):
            env.reset(seed=0, options=options)
    youth = gym.make("RoboInfant/Youth-v0").unwrapped
    with pytest.raises(ValueError, match="room_seed"):
        youth.reset(options={"room_seed": -2})
    vec = gym.make_vec("RoboInfant/Pursuit-v0", num_envs=3,
                       vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    for bad in ([0, 1], [0, 1, 25], [0, -1, 2], [0.5, 1, 2], ["a", "b", "c"]):
        with pytest.raises(ValueError, match="actions"):
            vec.step(np.array(bad))
    vec.step(np.array([0, 12, 24]))
    vec.close()

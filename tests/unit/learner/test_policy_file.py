"""A pursuit policy file round-trips its table and settings; anything wrong is one ValueError
naming the file."""

import dataclasses

import numpy as np
import pytest

from roboinfant.learner import pursuit
from roboinfant.learner.policy_file import load_policy, save_policy


def test_a_policy_round_trips_and_a_bad_one_names_its_file(tmp_path):
    q = np.random.default_rng(0).normal(size=(pursuit.N_STATES, pursuit.N_ACTIONS))
    cfg = dataclasses.replace(pursuit.PursuitConfig(), seed=7, total_steps=1234)
    path = str(tmp_path / "p.npz")
    save_policy(path, q, cfg, pursuit.Curve())
    back, cfg2 = load_policy(path)
    assert np.array_equal(back, q) and cfg2 == cfg
    with pytest.raises(ValueError, match="no such policy file"):
        load_policy(str(tmp_path / "missing.npz"))
    small = str(tmp_path / "small.npz")
    save_policy(small, q[:10], cfg, pursuit.Curve())
    with pytest.raises(ValueError, match="small.npz: Q table of shape"):
        load_policy(small)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a policy")
    with pytest.raises(ValueError, match="junk.npz"):
        load_policy(str(junk))

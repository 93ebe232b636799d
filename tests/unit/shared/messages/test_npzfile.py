"""Model and policy files that are not what they should be are named, each failure in words."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from roboinfant.learner import policy_file, youth
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.messages import npzfile
from roboinfant.tracker import obstacles

Q = np.zeros((2300, 25))
CFG = dataclasses.asdict(PursuitConfig())


def _write(path, **arrays) -> str:
    np.savez(path, **arrays)
    return str(path)


@pytest.mark.parametrize("arrays, message", [
    ({"config": json.dumps(CFG)}, r"it has no 'q' \(it holds 'config'\)"),
    ({"q": Q, "config": "{nope"}, "its 'config' is not JSON"),
    ({"q": Q, "config": "[1]"}, "its 'config' is not a table of settings"),
    ({"q": Q, "config": json.dumps({**CFG, "zzz": 1})},
     "its 'config' got an unexpected keyword argument 'zzz'"),
    ({"q": Q, "config": json.dumps({**CFG, "width": "wide"})},
     "its 'config' has width = 'wide', not a whole number"),
    ({"q": Q, "config": json.dumps({**CFG, "lem": 1})}, "has lem = 1, not true or false"),
    ({"q": Q, "config": json.dumps({**CFG, "gamma": 5})},
     r"has a setting out of range: --gamma must be in \(0, 1\)"),
    ({"q": np.array([{}], dtype=object), "config": json.dumps(CFG)},
     "its 'q' array is object data"),
    ({"q": np.full((2300, 25), "a"), "config": json.dumps(CFG)},
     "its 'q' array holds <U1 values, not numbers"),
])
def test_a_policy_of_the_wrong_makeup_is_named(tmp_path, arrays, message):
    path = _write(tmp_path / "p.npz", **arrays)
    with pytest.raises(ValueError, match=f"^{path}: not a pursuit policy.*{message}"):
        policy_file.load_policy(path)


def test_damaged_and_foreign_files_are_told_apart(tmp_path):
    good = _write(tmp_path / "good.npz", q=Q, config=json.dumps(CFG))
    q, cfg = policy_file.load_policy(good)
    assert q.shape == (2300, 25) and cfg == PursuitConfig()
    data = open(good, "rb").read()
    cases = {"cut.npz": data[: len(data) // 2], "empty.npz": b"", "text.npz": b"hello"}
    for name, body in cases.items():
        (tmp_path / name).write_bytes(body)
        with pytest.raises(ValueError, match="not a NumPy .npz archive, or a damaged one$"):
            policy_file.load_policy(str(tmp_path / name))
    np.save(tmp_path / "one.npy", Q)
    (tmp_path / "one.npy").rename(tmp_path / "one.npz")
    with pytest.raises(ValueError, match="a single .npy array, not an .npz archive$"):
        policy_file.load_policy(str(tmp_path / "one.npz"))
    (tmp_path / "dir.npz").mkdir()
    with pytest.raises(ValueError, match="no such policy file$"):
        policy_file.load_policy(str(tmp_path / "dir.npz"))
    with pytest.raises(ValueError, match="dir.npz: not a model: it is a directory$"):
        npzfile.read_arrays(str(tmp_path / "dir.npz"), ("q",), "model")


def test_youth_policy_and_model_loaders_say_the_same(tmp_path):
    path = _write(tmp_path / "p.npz", q=Q, config=json.dumps(CFG))
    with pytest.raises(ValueError, match="not a youth policy: it has no 'q_pursuit'"):
        youth.load(path)
    with pytest.raises(ValueError, match="^model .*not a sensorimotor model: it has no 'pmvf'"):
        obstacles.load_model(path, np.zeros((3, 2)), (240, 320))
    strings = _write(tmp_path / "s.npz", pmvf=np.array(["a"]), centers=np.array(["b"]))
    with pytest.raises(ValueError, match="its 'pmvf' array holds <U1 values, not numbers"):
        obstacles.load_model(strings, np.zeros((3, 2)), (240, 320))

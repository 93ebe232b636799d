"""A pursuit policy file: the Q table, its settings and its learning curve (no simulator)."""

from __future__ import annotations

import dataclasses
import json
import os

import numpy as np

from roboinfant.learner import pursuit
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.messages import npzfile


def save_policy(path: str, q: np.ndarray, cfg: PursuitConfig, curve: pursuit.Curve,
                reach: float = float("nan")) -> None:
    """Write the Q table, its settings, its learning curve and the bumper's reach childhood
    learned (camera heights; nan: none, ``science.reach``)."""
    np.savez(path, q=q, config=json.dumps(dataclasses.asdict(cfg)),
             curve_steps=np.array(curve.steps), curve_success=np.array(curve.success),
             reach=np.array(float(reach)))


def load_reach(path: str) -> float:
    """The bumper's reach a policy file holds (camera heights), nan where it holds none (an
    older file, or a policy trained without babyhood's model); ValueError on a bad value."""
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such policy file")
    z = npzfile.read_arrays(path, (), "pursuit policy", optional=("reach",))
    if "reach" not in z:
        return float("nan")
    value = np.asarray(z["reach"], float)
    if value.shape != () or (np.isfinite(value) and not 0 < float(value) <= 5.0):
        raise ValueError(f"{path}: a bumper reach of {value!r} camera heights, wants one "
                         "number in (0, 5]")
    return float(value)


def load_policy(path: str) -> tuple[np.ndarray, PursuitConfig]:
    """Read a policy file; ValueError naming the file on anything wrong."""
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such policy file")
    z = npzfile.read_arrays(path, ("q", "config"), "pursuit policy", texts=("config",))
    q = z["q"]
    cfg = npzfile.settings(PursuitConfig, z["config"], path, "pursuit policy", "config")
    if q.shape != (pursuit.N_STATES, pursuit.N_ACTIONS) or not np.isfinite(q).all():
        raise ValueError(f"{path}: Q table of shape {q.shape}, wants (2300, 25)")
    return q, cfg

"""Babyhood in one process (§3): random wandering through the renderer and the tracker's flow,
fitted as `babyhood fit` fits a recording."""

from __future__ import annotations

import numpy as np

from roboinfant.tracker.core import FlowTracker, TrackerConfig
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World


def babble_model(frames: int = 3000, seed: int = 0, env: str = "empty", hold: int = 15,
                 tracker: TrackerConfig | None = None):
    """Babyhood in one process (§3): random wandering through world_sim's renderer and the
    tracker's flow routine, each flow paired with the action for the frame before it, then
    the LMedS averages and the SVD (the same cores as the bus and ``babyhood fit``). Returns
    (Sensorimotor, window centres, grid shape)."""
    from roboinfant.learner import babyhood
    from roboinfant.learner.babble import Babbler
    from roboinfant.motor.core import MotorConfig, wheel_velocities
    cfg = tracker or TrackerConfig()
    world = World(envs.load(env), seed=seed)
    flow_tracker = FlowTracker(cfg)
    babbler = Babbler(hold=hold, seed=seed)
    motor = MotorConfig()
    seqs, vecs, valid, acts = [], [], [], []
    centers = None
    for k in range(frames):
        flow = flow_tracker.update(world.render(), 0, k)
        centers = flow.centers
        seqs.append(k)
        vecs.append(flow.vectors.reshape(-1, 2))
        valid.append(flow.valid.reshape(-1))
        a = babbler.next_action()
        acts.append(a)
        world.step(*wheel_velocities(motor, a))
    seq = np.array(seqs)
    pairs = babyhood.pair_flows(seq, np.array(vecs), np.array(valid), seq, np.array(acts))
    return babyhood.fit(pairs), centers, (cfg.rows, cfg.cols)

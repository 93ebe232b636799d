"""loop-childhood: closed-loop steps per second of childhood with a trained pursuit policy
deployed, five services as processes on the bus (`up childhood --policy`, lockstep), against
the same cores composed in one process without the bus, over the same seeded episodes; each
the median of three runs, the two ways alternating.

Per frame both run world_sim's step and render, the tracker's flow and target routine (§4.2.1),
the learner's greedy pursuit (the deployed table), the arbiter and the motor map. The policy is
trained first in the geometric world (about 10 s), as `train pursuit` does.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import time

import numpy as np

from benchmarks.bench_loop import over_bus
from benchmarks.common import report_loop
from roboinfant.arbiter.core import subsume
from roboinfant.lab import childhood, pursuit_training
from roboinfant.learner import policy_file, pursuit
from roboinfant.learner.online import PursuitAgent
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.learner.settings import format_starts
from roboinfant.motor.core import MotorConfig, wheel_velocities
from roboinfant.tracker.core import FlowTracker, TrackerConfig
from roboinfant.tracker.target import TargetConfig, TargetTracker
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World

ENV = "target"


def in_process(q: np.ndarray, cfg: PursuitConfig, starts: list, seconds: float) -> float:
    """Frames per second of world -> flow + target -> pursuit -> subsumption -> motor, one
    process, episode after episode over ``starts`` (each ended by contact or the step limit)."""
    mc = MotorConfig()
    agent = PursuitAgent(cfg, q.copy(), learn=False, epsilon=0.0)
    env = envs.load(ENV)
    k, episode, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        seed, d, b = starts[episode % len(starts)]
        world = World(env, seed=seed)
        world.reset((0.0, 0.0, 0.0), (d * math.cos(b), d * math.sin(b)))
        flow, target = FlowTracker(TrackerConfig()), TargetTracker(TargetConfig())
        img = world.render()
        u, v, dia, _ = world.target_image()
        target.select(img, (u - dia / 2, v - dia / 2, dia, dia))
        agent.begin(k)
        end = None
        while end is None and time.perf_counter() - t0 < seconds:
            flow.update(img, episode, k)
            seen = target.update(img)
            if world.state.touched:
                agent.contact(k)
            action, end = agent.observe(k, seen.found, seen.x if seen.found else 0.0,
                                        seen.size if seen.found else 0.0)
            chosen, _ = subsume(("pursuit",), {"pursuit": (action, True)})
            world.step(*wheel_velocities(mc, chosen))
            img = world.render()
            k += 1
        episode += 1
    return k / (time.perf_counter() - t0)


def main(seconds: float = 6.0) -> int:
    cfg = PursuitConfig()
    q, _ = pursuit_training.train(cfg, childhood.geometric_maker(cfg))
    starts = childhood.eval_starts(cfg, 60, ENV, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "pursuit.npz")
        policy_file.save_policy(path, q, cfg, pursuit.Curve())
        learner = f"--learner-args=--policy {path} --env {ENV} --starts {format_starts(starts)}"
        report_loop("loop-childhood", lambda: over_bus(seconds, "childhood", learner,
                                                       f"--world-sim-args=--env {ENV}"),
                    lambda: in_process(q, cfg, starts, seconds), target=250)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""learn-steps: environment steps per second of the vectorised geometric learner (64 worlds
stepped together) against the same learner stepping one world at a time, same run."""

from __future__ import annotations

import dataclasses
import sys
import time

from benchmarks.common import report
from roboinfant.learner import childhood, pursuit
from roboinfant.learner.pursuit import PursuitConfig


def rate(cfg: PursuitConfig) -> float:
    t0 = time.perf_counter()
    _, curve = pursuit.train(cfg, childhood.geometric_maker(cfg))
    return curve.steps[-1] / (time.perf_counter() - t0)


def main() -> int:
    base = PursuitConfig(eval_every=10**12, total_steps=400_000)  # no evaluations in the timing
    ours = rate(dataclasses.replace(base, envs=64))
    single = rate(dataclasses.replace(base, envs=1, total_steps=40_000))
    report("learn-steps", ours, single, "steps/s", higher_is_better=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

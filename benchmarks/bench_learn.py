"""Pursuit training's environment steps per second in the geometric worlds, same run:

- ``learn-steps``: 64 worlds stepped together against one world at a time, both as ``train``
  runs by default (compiled, ``pursuit_compiled``);
- ``learn-compiled``: those 64 worlds compiled against the same training in its Python loop
  (``--no-compiled``), which gives the same table bit for bit.

Each rate is timed after one short training of the same shape in the same process, so that the
compiled kernels' one-time load (about 0.7 s here, from numba's cache) is not in it.
"""

from __future__ import annotations

import dataclasses
import sys
import time

from benchmarks.common import REPEATS, report
from roboinfant.lab import childhood, pursuit_training
from roboinfant.learner.pursuit import PursuitConfig


def rate(cfg: PursuitConfig) -> float:
    """Environment frames per second of one ``pursuit.train`` of ``cfg``, after a short one."""
    pursuit_training.train(dataclasses.replace(cfg, total_steps=2_000),
                           childhood.geometric_maker(cfg))
    t0 = time.perf_counter()
    _, curve = pursuit_training.train(cfg, childhood.geometric_maker(cfg))
    return curve.steps[-1] / (time.perf_counter() - t0)


def main() -> int:
    base = PursuitConfig(eval_every=10**12, envs=64, total_steps=2_000_000)  # no evaluations
    ours, single, loop = [], [], []
    for _ in range(REPEATS):  # the three side by side in each repeat's minute
        ours.append(rate(base))
        single.append(rate(dataclasses.replace(base, envs=1, total_steps=200_000)))
        loop.append(rate(dataclasses.replace(base, compiled=False, total_steps=400_000)))
    report("learn-steps", ours, single, "steps/s", higher_is_better=True)
    report("learn-compiled", ours, loop, "steps/s", higher_is_better=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

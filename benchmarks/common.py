"""Shared bits of the benchmarks: timing and the one result line."""

from __future__ import annotations

import time
from collections.abc import Callable


def best_time(fn: Callable[[], object], repeat: int = 5, number: int = 50) -> float:
    """Best mean seconds per call over ``repeat`` rounds of ``number`` calls."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def report(name: str, ours: float, baseline: float, unit: str, higher_is_better: bool) -> str:
    """Print and return ``BENCH name=.. ours=.. baseline=.. unit=.. ratio=..``.

    ratio says how many times better ours is: baseline/ours for times, ours/baseline for rates.
    """
    ratio = ours / baseline if higher_is_better else baseline / ours
    line = (f"BENCH name={name} ours={ours:.6g} baseline={baseline:.6g} unit={unit} "
            f"ratio={ratio:.3f}")
    print(line, flush=True)
    return line


def report_loop(name: str, bus_rate: float, in_process: float, target: float) -> str:
    """The BENCH line of a closed loop over the bus against its cores in one process, and the
    two rates in words."""
    line = report(name, bus_rate, in_process, "steps/s", higher_is_better=True)
    print(f"{name}: {bus_rate:.0f} steps/s over the bus (target >= {target:.0f}), "
          f"{in_process:.0f} steps/s in one process", flush=True)
    return line

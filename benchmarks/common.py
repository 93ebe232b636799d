"""Shared bits of the benchmarks: timing and the one result line."""

from __future__ import annotations

import statistics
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


LOOP_REPEATS = 3  # a loop's rates: the median of this many runs each way, alternating


def report_loop(name: str, bus_rate: Callable[[], float], in_process: Callable[[], float],
                target: float, repeats: int = LOOP_REPEATS) -> str:
    """The BENCH line of a closed loop over the bus against its cores in one process: the
    medians of ``repeats`` runs of each, one after the other (this machine's speed moves from
    minute to minute), and the runs' rates in words."""
    bus, base = [], []
    for _ in range(repeats):
        bus.append(bus_rate())
        base.append(in_process())
    line = report(name, statistics.median(bus), statistics.median(base), "steps/s",
                  higher_is_better=True)
    print(f"{name}: {statistics.median(bus):.0f} steps/s over the bus (target >= {target:.0f};"
          f" runs {', '.join(f'{r:.0f}' for r in bus)}), {statistics.median(base):.0f} steps/s"
          f" in one process (runs {', '.join(f'{r:.0f}' for r in base)})", flush=True)
    return line

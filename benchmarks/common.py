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


REPEATS = 5  # every line: the median of this many repeats, ours and the baseline alternating
NOISY = 1.5  # a line whose ratios spread wider than this (max / min) says noisy=1


def interleaved(ours: Callable[[], float], baseline: Callable[[], float],
                repeats: int = REPEATS) -> tuple[list[float], list[float]]:
    """``repeats`` measurements of each, alternating ours, baseline, ours, ... (this machine's
    speed moves from minute to minute: each pair shares its minute)."""
    a, b = [], []
    for _ in range(repeats):
        a.append(ours())
        b.append(baseline())
    return a, b


def summary(ours: list[float], baseline: list[float], higher_is_better: bool
            ) -> tuple[float, float, float, float, float]:
    """(median ours, median baseline, median ratio, min ratio, max ratio) of paired repeats;
    a ratio says how many times better ours is (baseline/ours for times, ours/baseline for
    rates)."""
    ratios = [(o / b if higher_is_better else b / o) for o, b in zip(ours, baseline, strict=True)]
    return (statistics.median(ours), statistics.median(baseline), statistics.median(ratios),
            min(ratios), max(ratios))


def report(name: str, ours: float | list[float], baseline: float | list[float], unit: str,
           higher_is_better: bool) -> str:
    """Print and return ``BENCH name=.. ours=.. baseline=.. unit=.. ratio=.. min=.. max=..
    repeats=N`` (and ``noisy=1`` past NOISY): the medians of paired repeats and the median,
    least and greatest of their ratios. A single number is one repeat (its line says so)."""
    o = ours if isinstance(ours, list) else [ours]
    b = baseline if isinstance(baseline, list) else [baseline]
    mo, mb, ratio, lo, hi = summary(o, b, higher_is_better)
    noisy = " noisy=1" if lo > 0 and hi / lo > NOISY else ""
    line = (f"BENCH name={name} ours={mo:.6g} baseline={mb:.6g} unit={unit} "
            f"ratio={ratio:.3f} min={lo:.3f} max={hi:.3f} repeats={len(o)}{noisy}")
    print(line, flush=True)
    return line


LOOP_REPEATS = REPEATS  # a loop's rates: the median of this many runs each way, alternating


def report_loop(name: str, bus_rate: Callable[[], float], in_process: Callable[[], float],
                target: float, repeats: int = LOOP_REPEATS) -> str:
    """The BENCH line of a closed loop over the bus against its cores in one process: the
    medians of ``repeats`` runs of each, one after the other (this machine's speed moves from
    minute to minute), and the runs' rates in words."""
    bus, base = [], []
    for _ in range(repeats):
        bus.append(bus_rate())
        base.append(in_process())
    line = report(name, bus, base, "steps/s", higher_is_better=True)
    print(f"{name}: {statistics.median(bus):.0f} steps/s over the bus (target >= {target:.0f};"
          f" runs {', '.join(f'{r:.0f}' for r in bus)}), {statistics.median(base):.0f} steps/s"
          f" in one process (runs {', '.join(f'{r:.0f}' for r in base)})", flush=True)
    return line

"""Does Learning from Easy Missions (§4.1) turn learning time from exponential to about linear in
the task size? A family of pursuit tasks from easy to hard (farther and wider starts; in the
hardest the ball often starts out of view, so the lost states matter), and for each the
environment steps to a greedy success rate with LEM and with uniform starts, over seeds."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from roboinfant.lab import pursuit_training
from roboinfant.learner.pursuit import PursuitConfig

# (farthest start m, widest bearing rad): the camera sees about ±0.67 rad and 1 m
SIZES = ((0.45, 0.2), (0.6, 0.45), (0.75, 0.7), (0.9, 1.0))
EPISODE_FRAMES = 600  # 20 s: time to turn to a ball behind the robot and reach it 0.9 m away


@dataclass
class Row:
    """One task size: its ranges and the steps to the rate per seed (None: not within budget)."""

    size: int
    far: float
    wide: float
    lem: list[int | None]
    uniform: list[int | None]

    @staticmethod
    def typical(steps: list[int | None], budget: int) -> float:
        """The median over seeds, a run that never got there counted at the budget."""
        return float(np.median([budget if s is None else s for s in steps]))


def study(base: PursuitConfig, make_world: Callable[[PursuitConfig], Callable[[int], object]],
          seeds: list[int], budget: int, rate: float = 0.8,
          sizes: tuple[tuple[float, float], ...] = SIZES,
          progress: Callable[[str], None] | None = None) -> list[Row]:
    """For each task size and seed, train pursuit with LEM and with uniform starts until greedy
    success on the task's own hard starts reaches ``rate`` (or ``budget`` steps)."""
    rows = []
    for k, (far, wide) in enumerate(sizes, 1):
        got: dict[bool, list[int | None]] = {True: [], False: []}
        for lem in (True, False):
            for seed in seeds:
                cfg = replace(base, task_distance=far, task_bearing=wide, in_view=False,
                              lem=lem, seed=seed, total_steps=budget, stop_at=rate,
                              keep_best=False, max_steps=EPISODE_FRAMES)
                _, curve = pursuit_training.train(cfg, make_world(cfg))
                got[lem].append(curve.steps_to(rate))
                if progress is not None:
                    progress(f"size {k} ({far} m, ±{wide} rad) {'LEM' if lem else 'uniform'} "
                             f"seed {seed}: {got[lem][-1] or f'> {budget}'} steps (best "
                             f"greedy success {max(curve.success):.2f})")
        rows.append(Row(k, far, wide, got[True], got[False]))
    return rows


def figure(path: str, rows: list[Row], budget: int) -> str:
    """Steps to the rate against task size, LEM and uniform, one plot."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    x = [r.size for r in rows]
    for name, pick in (("LEM", lambda r: r.lem), ("uniform starts", lambda r: r.uniform)):
        ax.plot(x, [Row.typical(pick(r), budget) for r in rows], "o-", label=name)
        for r in rows:
            ax.scatter([r.size] * len(pick(r)), [budget if s is None else s for s in pick(r)],
                       s=8, alpha=0.4)
    ax.axhline(budget, ls=":", c="gray", lw=1)
    ax.set_xticks(x, [f"{r.size}\n{r.far} m ±{r.wide}" for r in rows])
    ax.set_xlabel("task size (farthest start, widest bearing)")
    ax.set_ylabel("environment steps to 80 % greedy success")
    ax.set_title("Learning from Easy Missions against uniform starts")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path

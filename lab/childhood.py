"""`roboinfant train pursuit` and `roboinfant eval pursuit`: the glue around ``pursuit``.

Training runs in the geometric world (the paper's computer simulation); evaluation runs there or
through the pixel pipeline (world_sim rendering + the tracker's target routine, in one process).
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import numpy as np

from roboinfant.learner import pursuit
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.motor.core import MotorConfig, wheel_velocities
from roboinfant.world_sim import envs
from roboinfant.world_sim.geometric import GeometricWorld, WorldBody


def wheel_table(motor: MotorConfig | None = None) -> np.ndarray:
    """(25, 2) wheel velocities per action: the motor core's map."""
    m = motor or MotorConfig()
    return np.array([wheel_velocities(m, a) for a in range(pursuit.N_ACTIONS)])


def true_body(environment: envs.Environment) -> WorldBody:
    """The environment's true body (its ``[body]``, or today's) moving by the motor's map: an
    evaluation's geometric world and the planner's, never a trainer's."""
    return WorldBody.truth(environment.body, wheel_table(), f"environment {environment.name}")


def geometric_maker(cfg: PursuitConfig, env: str = "target", noise: float | None = None,
                    seed: int = 0, body: WorldBody | None = None
                    ) -> Callable[[int], GeometricWorld]:
    """A factory of geometric worlds with the environment's ball, moving and seeing by ``body``:
    a trainer's is the robot's model of itself (``self_model``); None, an evaluation's, is the
    environment's true body."""
    environment = envs.load(env)
    spec = environment.target_spec()
    if spec is None:
        raise ValueError(f"environment {env!r} has no target")
    moves = body or true_body(environment)
    return lambda n: moves.world(n, target=spec,
                                 noise_px=cfg.noise_px if noise is None else noise, seed=seed)


def pixel_maker(env: str, seed: int) -> Callable[[int], object]:
    """A factory of in-process pixel pipelines (render + target tracker)."""
    from roboinfant.lab.pixel_pursuit import PixelPursuit
    table = wheel_table()
    return lambda n: PixelPursuit(n, table, env=env, seed=seed)


def progress_bar(total: int, out=None) -> Callable[[int, float, int], None]:
    """A one-line-per-evaluation progress bar."""
    def show(step: int, success: float, level: int) -> None:
        filled = int(30 * min(step / total, 1.0))
        print(f"[{'#' * filled}{' ' * (30 - filled)}] {100 * step / total:5.1f}%  "
              f"steps={step:>8}  greedy success={success:.3f}  LEM level={level}",
              file=out or sys.stdout, flush=True)
    return show


def curve_figure(path: str, curves: dict[str, pursuit.Curve]) -> None:
    """Learning curves (greedy success on hard starts against environment steps), one figure."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, c in curves.items():
        ax.plot(c.steps, c.success, label=name)
    ax.axhline(0.8, color="gray", lw=0.8, ls="--")
    ax.set(xlabel="environment steps (frames)", ylabel="greedy success on hard starts",
           ylim=(0, 1.02), title="Target pursuit: learning curves")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def eval_starts(cfg: PursuitConfig, episodes: int, env: str, seed: int
                ) -> list[tuple[int, float, float]]:
    """The seeded hard in-view starts of an evaluation: (world seed, distance, bearing) per
    episode, episode i in a world seeded ``seed + i`` (as the pixel pipeline seeds it) and its
    start drawn from its own seed, so the first k episodes of any evaluation are the same."""
    maker = geometric_maker(cfg, env, noise=0.0)
    out = []
    for i in range(episodes):
        d, b = pursuit.in_view_starts(cfg, maker, np.random.default_rng([seed, i]), 1,
                                      cfg.lem_levels - 1)
        out.append((seed + i, float(d[0]), float(b[0])))
    return out


def outcomes(q: np.ndarray | None, cfg: PursuitConfig, starts: list[tuple[int, float, float]],
             pixels: bool, env: str, seed: int,
             progress: Callable[[int], None] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(success, frames) per start, greedy from ``q`` (ties by the fixed order, as on the bus)
    or random (q None); in the geometric world or through pixels (``progress``: episodes
    ended so far)."""
    d = np.array([s[1] for s in starts])
    b = np.array([s[2] for s in starts])
    make = pixel_maker(env, seed) if pixels else geometric_maker(cfg, env, noise=0.0)
    if q is None:
        policy = lambda s, r: r.integers(0, pursuit.N_ACTIONS, len(s))  # noqa: E731
    else:
        policy = lambda s, r: pursuit.greedy(q, s, None)  # noqa: E731
    return pursuit.run_episodes(cfg, make, policy, d, b, seed, progress)


def summary(succ: np.ndarray, steps: np.ndarray) -> tuple[float, float]:
    """(success rate, mean frames to contact)."""
    return float(succ.mean()), float(steps[succ].mean()) if succ.any() else float("nan")


def evaluate(q: np.ndarray | None, cfg: PursuitConfig, episodes: int, pixels: bool, env: str,
             seed: int) -> tuple[float, float]:
    """(success rate, mean frames to contact) on seeded in-view hard starts; q None: random."""
    return summary(*outcomes(q, cfg, eval_starts(cfg, episodes, env, seed), pixels, env, seed))

"""Childhood's jobs as functions that return what they measured (§4): pursuit trained, the LEM
study, and a policy evaluated in the geometric world, through pixels or on the bus. The command
line prints their results; the bring-up reads them."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
from collections.abc import Callable
from dataclasses import dataclass

from roboinfant.learner.pursuit import PursuitConfig

Say = Callable[[str], None]


def quiet(_text: str) -> None:
    """A job's progress lines, said to nobody."""
    return None


@dataclass(frozen=True)
class PursuitTraining:
    """What `train pursuit` measured."""

    steps: int
    seconds: float
    success: float  # the final greedy success (the best one with keep_best)
    lem_speedup: float  # steps to 80 %, uniform over LEM (nan: no comparison run)
    reached_90: int | None  # steps to 90 % greedy success
    figure: str
    reach: float = float("nan")  # the bumper's radius learned from contacts (camera heights)
    reach_contacts: int = 0  # the contacts it was learned from


def train_pursuit(cfg: PursuitConfig, env: str, output: str, figure: str | None = None,
                  compare_uniform: bool = False, say: Say = quiet,
                  model: str | None = None) -> PursuitTraining:
    """Q-learn pursuit in the geometric world (§4.2, LEM), moving by the robot's model of itself
    (``model``: babyhood's file, else the drawing), write the policy and its learning curve;
    ValueError on a bad configuration, world or model."""
    from roboinfant.lab import childhood, self_model
    from roboinfant.lab.pursuit_training import timed_train
    from roboinfant.learner import policy_file
    body = _body_of(model)
    make = childhood.geometric_maker(cfg, env, seed=cfg.seed, body=body)
    say(f"training pursuit ({'LEM' if cfg.lem else 'uniform starts'}) for {cfg.total_steps} "
        f"steps in {cfg.envs} geometric worlds ({env}), moving as {self_model.describe(body)}")
    q, curve, secs = timed_train(cfg, make, childhood.progress_bar(cfg.total_steps))
    reach, contacts = float("nan"), 0
    if model:  # the robot's own body: it learns how far its bumper reaches
        reach, contacts = learn_reach(q, cfg, model, env, REACH_EPISODES, REACH_SEED + cfg.seed)
        say(f"the bumper's reach from {contacts} contacts with the ball through the camera: "
            + (f"{reach:.3f} camera heights" if math.isfinite(reach) else
               "too few; the drawing's"))
    policy_file.save_policy(output, q, cfg, curve, reach)
    curves = {"LEM" if cfg.lem else "uniform": curve}
    speedup = float("nan")
    if compare_uniform:
        other = dataclasses.replace(cfg, lem=not cfg.lem)
        say(f"training the comparison ({'LEM' if other.lem else 'uniform starts'})")
        _, c2, _ = timed_train(other, make, childhood.progress_bar(other.total_steps))
        curves["LEM" if other.lem else "uniform"] = c2
        lem_c, uni_c = (curve, c2) if cfg.lem else (c2, curve)
        a, b = uni_c.steps_to(0.8), lem_c.steps_to(0.8)
        speedup = (a / b) if a and b else float("nan")
        say(f"steps to 80 %: LEM {b}, uniform {a}")
    figure = figure or os.path.splitext(output)[0] + "_curve.png"
    childhood.curve_figure(figure, curves)
    final = max(curve.success) if cfg.keep_best else curve.success[-1]
    return PursuitTraining(int(curve.steps[-1]), secs, float(final), speedup,
                           curve.steps_to(0.9), figure, reach, contacts)


REACH_EPISODES = 8  # childhood's play with the ball through its camera, after training
REACH_SEED = 7000  # its rooms' seeds: apart from every evaluation's (100 on) and held-out's


def learn_reach(q, cfg: PursuitConfig, model: str, env: str, episodes: int, seed: int
                ) -> tuple[float, int]:
    """(reach, contacts): the bumper's radius in camera heights, learned from the ball's image
    at each contact (``science.reach``) while the trained policy pursues it through the camera
    in ``episodes`` rendered rooms of ``env`` (its body), from hard in-view starts."""
    import numpy as np

    from roboinfant.lab import childhood
    from roboinfant.lab.pixel_pursuit import PixelPursuit
    from roboinfant.learner import pursuit
    from roboinfant.science import egomotion
    from roboinfant.science import reach as bumper
    starts = childhood.eval_starts(cfg, episodes, env, seed)
    played: list[PixelPursuit] = []

    def make(n: int) -> PixelPursuit:
        played.append(PixelPursuit(n, childhood.wheel_table(), env=env, seed=seed))
        return played[-1]
    pursuit.run_episodes(cfg, make, lambda s, r: pursuit.greedy(q, s, None),
                         np.array([s[1] for s in starts]), np.array([s[2] for s in starts]),
                         seed)
    return bumper.bumper_reach(egomotion.from_model(model), np.array(played[0].contacts))


def _body_of(model: str | None):
    """The body a pursuit trainer moves by (``self_model.of_model``); ValueError naming
    --model."""
    from roboinfant.lab import self_model
    try:
        return self_model.of_model(model)
    except ValueError as exc:
        raise ValueError(f"--model {exc}") from None


@dataclass(frozen=True)
class LemStudy:
    """What the LEM study measured: its rows (one per task size) and the hardest size's
    speed-up."""

    rows: list
    seeds: list[int]
    budget: int
    speedup_hardest: float
    figure: str


def study_lem(cfg: PursuitConfig, env: str, seeds: list[int], figure: str,
              say: Say = quiet, model: str | None = None) -> LemStudy:
    """Steps to 80 % with LEM and with uniform starts per task size (§4.2's claim), each run
    up to ``cfg.total_steps`` in worlds moving by the robot's model of itself (``model``, as
    ``train_pursuit``); the figure."""
    from roboinfant.lab import childhood, lem_study
    body = _body_of(model)
    budget = cfg.total_steps
    say(f"LEM study: {len(lem_study.SIZES)} task sizes x {len(seeds)} seeds x (LEM, uniform), "
        f"up to {budget} steps each, to 80 % greedy success on each task's hard starts")
    rows = lem_study.study(cfg, lambda c: childhood.geometric_maker(c, env, seed=c.seed,
                                                             body=body),
                           seeds, budget, progress=lambda text: say("  " + text))
    hard = rows[-1]
    speed = lem_study.Row.typical(hard.uniform, budget) / lem_study.Row.typical(hard.lem, budget)
    lem_study.figure(figure, rows, budget)
    return LemStudy(rows, seeds, budget, speed, figure)


@dataclass(frozen=True)
class PursuitEpisode:
    """One evaluated episode: its start and outcome."""

    seed: int
    distance: float
    bearing: float
    success: bool
    frames: int
    held: int = 0  # frames world_sim stepped without their command (bus only)


@dataclass(frozen=True)
class PursuitEval:
    """A policy's episodes beside the random policy's, as a user counts them."""

    world: str  # geometric, pixels, bus or local
    env: str
    episodes: list[PursuitEpisode]
    success: float
    mean_steps: float
    random_success: float  # nan: the yardstick was not run
    random_mean_steps: float


def evaluate_pursuit(policy: str, episodes: int, env: str, seed: int, world: str = "geometric",
                     baseline: bool = True, listen: str = "", log: io.TextIOBase | None = None,
                     record: str | None = None, bar: Callable | None = None
                     ) -> PursuitEval:
    """Success rate and mean steps to contact of a policy file on seeded in-view starts, beside
    a random policy's on the same starts; ValueError on a bad file, RuntimeError when the bus
    run ends early. ``bar(what, total)`` makes a progress callback (a context manager)."""
    import numpy as np

    from roboinfant.lab import childhood
    from roboinfant.learner import policy_file
    q, cfg = policy_file.load_policy(policy)
    starts = childhood.eval_starts(cfg, episodes, env, seed)
    held = [0] * len(starts)
    bar = bar or _no_bar
    if world in ("bus", "local"):
        from roboinfant.lab import bus_eval
        eps = bus_eval.run_pursuit(os.path.abspath(policy), starts, env, cfg.max_steps, listen,
                                   log or io.StringIO(), timeout=60 + 30 * len(starts),
                                   record=record, local=world == "local")
        got = [e.outcome(cfg.max_steps) for e in eps]
        succ = np.array([g[0] for g in got])
        steps = np.array([g[2] for g in got])
        held = [e.held for e in eps]
    else:
        with bar("eval pursuit", len(starts)) as progress:
            succ, steps = childhood.outcomes(q, cfg, starts, world == "pixels", env, seed,
                                             progress)
    rnd = (float("nan"), float("nan"))
    if baseline:
        with bar("random baseline", len(starts)) as progress:
            rnd = childhood.summary(*childhood.outcomes(None, cfg, starts, world != "geometric",
                                                        env, seed, progress))
    ours = childhood.summary(succ, steps)
    eps_out = [PursuitEpisode(int(s), float(d), float(b), bool(ok), int(n), int(h))
               for (s, d, b), ok, n, h in zip(starts, succ, steps, held, strict=True)]
    return PursuitEval(world, env, eps_out, float(ours[0]), float(ours[1]), float(rnd[0]),
                       float(rnd[1]))


def _no_bar(_what: str, _total: int) -> contextlib.AbstractContextManager:
    return contextlib.nullcontext(lambda _ended: None)


def share_equal(bus: list, pixels: list) -> float:
    """The share of the bus run's episodes equal to the same pixel episodes (every field: the
    start or room, the outcome, the frames, the actions where kept, and none held); ValueError
    when there are none to compare."""
    if not bus or len(pixels) < len(bus):
        raise ValueError("no episodes to compare the bus with the pixels")
    return sum(a == b for a, b in zip(bus, pixels[:len(bus)], strict=True)) / len(bus)


"""`train` and `eval`: childhood and youth off the bus."""

from __future__ import annotations

import argparse
import dataclasses
import os
from collections.abc import Callable

from roboinfant.cli.common import (
    CliError,
)
from roboinfant.cli.errors import at_least


def cmd_train(args: argparse.Namespace) -> int:
    """Q-learn pursuit in the geometric world; learning curve; TRAIN line."""
    if args.task == "avoid":
        from roboinfant.cli.youth import cmd_train_avoid
        args.output = args.output or "youth.npz"
        return cmd_train_avoid(args)
    if args.task == "detour":
        from roboinfant.cli.youth import cmd_train_detour
        args.output = args.output or "youth.npz"
        return cmd_train_detour(args)
    for flag, value in (("--model", args.model), ("--pursuit", args.pursuit),
                        ("--switch-px", args.switch_px)):
        if value is not None:
            raise CliError(f"{flag}: a flag of `train avoid`, not of `train pursuit`")
    args.output = args.output or "pursuit.npz"
    args.env = args.env or "target"
    from roboinfant import config as cfgmod
    from roboinfant.lab import childhood
    from roboinfant.lab.pursuit_training import timed_train
    from roboinfant.learner import policy_file
    from roboinfant.learner.pursuit import PursuitConfig
    try:
        cfg = cfgmod.from_args(PursuitConfig, args)
        make = childhood.geometric_maker(cfg, args.env, seed=cfg.seed)
    except (ValueError, TypeError) as exc:
        raise CliError(str(exc)) from None
    if args.study:
        return lem_study_cmd(args, cfg)
    print(f"training pursuit ({'LEM' if cfg.lem else 'uniform starts'}) for {cfg.total_steps} "
          f"steps in {cfg.envs} geometric worlds ({args.env})", flush=True)
    q, curve, secs = timed_train(cfg, make, childhood.progress_bar(cfg.total_steps))
    policy_file.save_policy(args.output, q, cfg, curve)
    curves = {"LEM" if cfg.lem else "uniform": curve}
    extra = ""
    if args.compare_uniform:
        other = dataclasses.replace(cfg, lem=not cfg.lem)
        print(f"training the comparison ({'LEM' if other.lem else 'uniform starts'})",
              flush=True)
        _, c2, _ = timed_train(other, make, childhood.progress_bar(other.total_steps))
        curves["LEM" if other.lem else "uniform"] = c2
        lem_c, uni_c = (curve, c2) if cfg.lem else (c2, curve)
        a, b = uni_c.steps_to(0.8), lem_c.steps_to(0.8)
        speedup = (a / b) if a and b else float("nan")
        extra = f" lem_speedup={speedup:.2f}"
        print(f"steps to 80 %: LEM {b}, uniform {a}", flush=True)
    figure = args.figure or os.path.splitext(args.output)[0] + "_curve.png"
    childhood.curve_figure(figure, curves)
    print(f"policy written to {args.output}; learning curve {figure}")
    reached = curve.steps_to(0.9)
    print(f"reached 90 % greedy success after {reached} steps" if reached else
          "did not reach 90 % greedy success", flush=True)
    final = max(curve.success) if cfg.keep_best else curve.success[-1]
    print(f"TRAIN steps={curve.steps[-1]} seconds={secs:.2f} success={final:.3f}" + extra)
    return 0


def lem_study_cmd(args: argparse.Namespace, cfg) -> int:
    """`train pursuit --study lem`: steps to 80 % with LEM and uniform starts per task size."""
    from roboinfant.lab import childhood, lem_study
    seeds = list(range(cfg.seed, cfg.seed + args.study_seeds))
    budget = cfg.total_steps
    print(f"LEM study: {len(lem_study.SIZES)} task sizes x {len(seeds)} seeds x (LEM, uniform), "
          f"up to {budget} steps each, to 80 % greedy success on each task's hard starts",
          flush=True)
    rows = lem_study.study(cfg, lambda c: childhood.geometric_maker(c, args.env, seed=c.seed),
                           seeds, budget, progress=lambda text: print("  " + text, flush=True))
    for r in rows:
        print(f"LEMSTUDY size={r.size} far={r.far} wide={r.wide} "
              f"lem_steps={lem_study.Row.typical(r.lem, budget):.0f} "
              f"uniform_steps={lem_study.Row.typical(r.uniform, budget):.0f} "
              f"lem_reached={sum(s is not None for s in r.lem)}/{len(seeds)} "
              f"uniform_reached={sum(s is not None for s in r.uniform)}/{len(seeds)}")
    hard = rows[-1]
    speed = lem_study.Row.typical(hard.uniform, budget) / lem_study.Row.typical(hard.lem, budget)
    path = args.figure or "lem_study.png"
    lem_study.figure(path, rows, budget)
    print(f"figure: {path} (runs that never reached 80 % count at the budget, {budget})")
    print(f"LEMSTUDY lem_speedup_hardest={speed:.2f}")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    """Success rate and mean steps of a policy beside a random policy's; EVAL line."""
    if args.task == "detection":
        from roboinfant.cli.youth import cmd_eval_detection
        return cmd_eval_detection(args)
    if not args.policy:
        raise CliError(f"eval {args.task} needs --policy FILE.npz")
    if args.task == "youth":
        from roboinfant.cli.youth import cmd_eval_youth
        if args.env is None:
            args.env = "youth"
        return cmd_eval_youth(args)
    if args.env is None:
        args.env = "target"
    from roboinfant.lab import childhood
    from roboinfant.learner import policy_file
    if args.bus and args.pixels:
        raise CliError("--bus and --pixels: choose one (the bus runs the pixel pipeline)")
    try:
        q, cfg = policy_file.load_policy(args.policy)
        starts = childhood.eval_starts(cfg, args.episodes, args.env, args.seed)
        held = [0] * len(starts)  # frames world_sim stepped without their command (bus only)
        if args.bus:
            succ, steps, held = _bus_outcomes(args, cfg, starts)
        else:
            with _EpisodeBar("eval pursuit", len(starts)) as bar:
                succ, steps = childhood.outcomes(q, cfg, starts, args.pixels, args.env,
                                                 args.seed, bar)
        rnd = (float("nan"), float("nan"))
        if args.baseline:
            with _EpisodeBar("random baseline", len(starts)) as bar:
                rnd = childhood.summary(*childhood.outcomes(
                    None, cfg, starts, args.pixels or args.bus, args.env, args.seed, bar))
    except ValueError as exc:
        raise CliError(str(exc)) from None
    ours = childhood.summary(succ, steps)
    world = "bus" if args.bus else "pixels" if args.pixels else "geometric"
    if args.list:
        for i, ((seed, d, b), ok, n, h) in enumerate(zip(starts, succ, steps, held,
                                                           strict=True)):
            print(f"EPISODE {i} seed={seed} distance={d:.3f} bearing={b:.3f} "
                  f"success={int(ok)} frames={int(n)}" + (f" held={h}" if h else ""))
    print(f"policy {args.policy}: success {ours[0]:.3f}, mean steps to contact {ours[1]:.1f}; "
          f"random policy: success {rnd[0]:.3f} ({args.episodes} seeded in-view starts, "
          f"{args.env}, {world})")
    print(f"EVAL success={ours[0]:.3f} random_success={rnd[0]:.3f} mean_steps={ours[1]:.1f} "
          f"episodes={args.episodes} world={world}")
    return 0


class _EpisodeBar:
    """A progress bar of episodes ended, on a terminal only (tqdm), as a ``progress``
    callback."""

    def __init__(self, what: str, total: int) -> None:
        from tqdm import tqdm
        self.bar = tqdm(total=total, desc=what, unit="episode", disable=None, leave=False)

    def __enter__(self) -> _EpisodeBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.close()

    def __call__(self, ended: int) -> None:
        if ended > self.bar.n:
            self.bar.update(ended - self.bar.n)


def _bus_outcomes(args: argparse.Namespace, cfg, starts) -> tuple:
    """(success, frames, held events) of the episodes through the five processes (`up
    childhood`, embedded router)."""
    import numpy as np

    from roboinfant.cli.common import on_bus
    from roboinfant.lab import bus_eval
    eps = on_bus(args, lambda log: bus_eval.run_pursuit(
        os.path.abspath(args.policy), starts, args.env, cfg.max_steps, args.listen, log,
        timeout=60 + 30 * len(starts), record=args.record))
    got = [e.outcome(cfg.max_steps) for e in eps]
    return (np.array([g[0] for g in got]), np.array([g[2] for g in got]),
            [e.held for e in eps])


def add_parsers(sub) -> None:
    """This family's subcommands."""
    from roboinfant import config as cfgmod
    from roboinfant.learner.pursuit import PursuitConfig
    tr = sub.add_parser("train", help="train pursuit or obstacle tracking/avoidance (geometric)")
    tr.add_argument("task", choices=["pursuit", "avoid", "detour"],
                    help="pursuit (childhood), avoid (obstacle tracking, then avoidance) or "
                         "detour (the learned detour, into an existing youth policy file)")
    tr.add_argument("-o", "--output", default=None,
                    help="policy file (default pursuit.npz, or youth.npz for avoid and detour)")
    tr.add_argument("--figure", default=None, help="learning-curve PNG (default: beside -o)")
    tr.add_argument("--env", default=None, help="pursuit: target (default) or moving-target")
    tr.add_argument("--compare-uniform", action="store_true",
                    help="also train from uniform starts and print lem_speedup")
    tr.add_argument("--study", choices=["lem"], default=None,
                    help="lem: steps to 80 %% with LEM and uniform starts over task sizes "
                         "(--total-steps is each run's budget)")
    tr.add_argument("--study-seeds", type=at_least(1), default=3, help="seeds per size and method")
    cfgmod.add_arguments(tr, PursuitConfig)
    ev = sub.add_parser("eval", help="evaluate a pursuit or youth policy, or obstacle detection")
    ev.add_argument("task", choices=["pursuit", "youth", "detection"])
    ev.add_argument("--policy", default=None, help="pursuit, youth: the policy file")
    ev.add_argument("--episodes", type=at_least(1), default=100)
    ev.add_argument("--pixels", action="store_true", help="through rendering and the tracker")
    ev.add_argument("--bus", action="store_true",
                    help="through the five processes (lockstep, embedded router); the same "
                         "episodes as --pixels")
    ev.add_argument("--list", action="store_true", help="one EPISODE line per episode")
    ev.add_argument("-l", "--listen", default="tcp/127.0.0.1:7447",
                    help="--bus: the embedded router's endpoint")
    ev.add_argument("--bus-log", default=None, metavar="FILE",
                    help="--bus: write the services' output here")
    ev.add_argument("--record", default=None, metavar="FILE.mcap",
                    help="--bus: record every stream of the run")
    ev.add_argument("--baseline", action=argparse.BooleanOptionalAction, default=True,
                    help="also run the yardsticks on the same episodes: the random policy (and "
                         "for youth the paper's rule and pursuit alone)")
    ev.add_argument("--env", default=None,
                    help="pursuit: target or moving-target; youth: youth or youth-moving")
    ev.add_argument("--seed", type=at_least(0), default=100)
    from roboinfant.cli import youth as cli_youth
    cli_youth.add_parsers(tr, ev)


HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    "train": cmd_train,
    "eval": cmd_eval,
}

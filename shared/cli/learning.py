"""`train` and `eval`: childhood and youth off the bus."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from roboinfant.cli.common import CliError, on_bus, say, world_of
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
    for flag, value in (("--pursuit", args.pursuit), ("--switch-px", args.switch_px)):
        if value is not None:
            raise CliError(f"{flag}: a flag of `train avoid`, not of `train pursuit`")
    args.output = args.output or "pursuit.npz"
    args.env = args.env or "target"
    from roboinfant.lab import childhood_runs
    from roboinfant.learner.pursuit import PursuitConfig
    from roboinfant.runtime import config as cfgmod
    try:
        cfg = cfgmod.from_args(PursuitConfig, args)
        if args.study:
            return lem_study_cmd(args, cfg)
        t = childhood_runs.train_pursuit(cfg, args.env, args.output, args.figure,
                                         args.compare_uniform, say, model=args.model)
    except (ValueError, TypeError) as exc:
        raise CliError(str(exc)) from None
    print(f"policy written to {args.output}; learning curve {t.figure}")
    print(f"reached 90 % greedy success after {t.reached_90} steps" if t.reached_90 else
          "did not reach 90 % greedy success", flush=True)
    extra = f" lem_speedup={t.lem_speedup:.2f}" if args.compare_uniform else ""
    if args.model:  # the bumper's reach, learned from contacts through the camera
        extra += f" reach_h={t.reach:.3f} reach_contacts={t.reach_contacts}"
    print(f"TRAIN steps={t.steps} seconds={t.seconds:.2f} success={t.success:.3f}" + extra)
    return 0


def lem_study_cmd(args: argparse.Namespace, cfg) -> int:
    """`train pursuit --study lem`: steps to 80 % with LEM and uniform starts per task size."""
    from roboinfant.lab import childhood_runs, lem_study
    seeds = list(range(cfg.seed, cfg.seed + args.study_seeds))
    st = childhood_runs.study_lem(cfg, args.env, seeds, args.figure or "lem_study.png", say,
                                  model=args.model)
    for r in st.rows:
        print(f"LEMSTUDY size={r.size} far={r.far} wide={r.wide} "
              f"lem_steps={lem_study.Row.typical(r.lem, st.budget):.0f} "
              f"uniform_steps={lem_study.Row.typical(r.uniform, st.budget):.0f} "
              f"lem_reached={sum(s is not None for s in r.lem)}/{len(seeds)} "
              f"uniform_reached={sum(s is not None for s in r.uniform)}/{len(seeds)}")
    print(f"figure: {st.figure} (runs that never reached 80 % count at the budget, "
          f"{st.budget})")
    print(f"LEMSTUDY lem_speedup_hardest={st.speedup_hardest:.2f}")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    """Success rate and mean steps of a policy beside a random policy's; EVAL line."""
    world = world_of(args)
    unused_flags(args, args.task, "pixels" if args.task == "detection" else world)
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
    from roboinfant.lab import childhood_runs
    if world == "local" and args.record:
        raise CliError("--record: the local bus has no recorder; use --bus")
    try:
        ev = on_bus(args, lambda log: childhood_runs.evaluate_pursuit(
            args.policy, args.episodes, args.env, args.seed, world, args.baseline, args.listen,
            log, args.record, _EpisodeBar)) if world in ("bus", "local") else \
            childhood_runs.evaluate_pursuit(
            args.policy, args.episodes, args.env, args.seed, world, args.baseline,
            bar=_EpisodeBar)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.list:
        for i, e in enumerate(ev.episodes):
            print(episode_line(i, e))
    print(f"policy {args.policy}: success {ev.success:.3f}, mean steps to contact "
          f"{ev.mean_steps:.1f}; random policy: success {ev.random_success:.3f} "
          f"({args.episodes} seeded in-view starts, {args.env}, {world})")
    print(f"EVAL success={ev.success:.3f} random_success={ev.random_success:.3f} "
          f"mean_steps={ev.mean_steps:.1f} episodes={args.episodes} world={world}")
    return 0


def episode_line(i: int, e) -> str:
    """An evaluated pursuit episode's EPISODE line."""
    return (f"EPISODE {i} seed={e.seed} distance={e.distance:.3f} bearing={e.bearing:.3f} "
            f"success={int(e.success)} frames={e.frames}" + (f" held={e.held}" if e.held else ""))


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


def add_parsers(sub) -> None:
    """This family's subcommands."""
    from roboinfant.learner.settings import PursuitConfig
    from roboinfant.runtime import config as cfgmod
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
    ev = sub.add_parser("eval", help="evaluate a pursuit or youth policy, or obstacle detection",
                        description="Evaluate a pursuit or youth policy, or obstacle detection. "
                        "A flag its task does not read (the youth flags for pursuit, the policy "
                        "and world flags for detection), or a bus flag (--listen, --bus-log, "
                        "--record) without --bus or --local, is refused in one line, never "
                        "ignored.")
    ev.add_argument("task", choices=["pursuit", "youth", "detection"])
    ev.add_argument("--policy", default=None, help="pursuit, youth: the policy file")
    ev.add_argument("--episodes", type=at_least(1), default=100)
    ev.add_argument("--pixels", action="store_true", help="through rendering and the tracker")
    ev.add_argument("--bus", action="store_true",
                    help="through the five processes (lockstep, embedded router); the same "
                         "episodes as --pixels")
    ev.add_argument("--local", action="store_true",
                    help="through the five services' own code in this process, on the local "
                         "bus (the graph file; no processes, no zenoh): the same episodes as "
                         "--bus")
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
    from roboinfant.cli.youth import add_parsers as youth_parsers
    youth_parsers(tr, ev)
    # each flag's names and default: what a run was given, for `unused_flags`
    ev.set_defaults(_flags={a.dest: (tuple(a.option_strings), a.default)
                            for a in ev._actions if a.option_strings and a.dest != "help"})


# what each `eval` task reads, and the worlds a flag needs (any other flag given is refused:
# a flag accepted and then ignored is a run the user did not ask for)
EVAL_READS = {
    "pursuit": {"policy", "episodes", "pixels", "bus", "local", "list", "listen", "bus_log",
                "record", "baseline", "env", "seed"},
    "youth": {"policy", "episodes", "pixels", "bus", "local", "list", "listen", "bus_log",
              "record", "baseline", "env", "seed", "model", "figures", "learned", "reference",
              "planner", "switch_px"},
    "detection": {"model", "episodes", "env", "seed"},
}
NEEDS_WORLD = {"listen": ("bus",), "bus_log": ("bus", "local"), "record": ("bus", "local")}


def unused_flags(args: argparse.Namespace, task: str, world: str) -> None:
    """CliError naming the first flag given that ``task`` in ``world`` would not use."""
    for dest, (names, default) in getattr(args, "_flags", {}).items():
        value = getattr(args, dest, default)
        if value == default:
            continue
        name = next((n for n in names if n.startswith("--no-")), names[-1]) \
            if value is False and default is True else names[-1]
        if dest not in EVAL_READS[task]:
            uses = [t for t, reads in EVAL_READS.items() if dest in reads]
            raise CliError(f"{name}: a flag of `eval {' or '.join(uses)}`, not of `eval {task}`")
        worlds = NEEDS_WORLD.get(dest)
        if worlds and world not in worlds:
            raise CliError(f"{name}: only with {' or '.join('--' + w for w in worlds)}")
    if task == "youth" and args.model and world == "geometric" and not args.figures:
        raise CliError("--model: eval youth reads it through pixels (--pixels, --bus, --local) "
                       "or for --figures' Fig. 11")


HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    "train": cmd_train,
    "eval": cmd_eval,
}

"""`roboinfant train avoid`, `train detour`, `eval youth` and `eval detection` (§4.3, §5):
their flags checked, the lab's jobs run, their lines printed."""

from __future__ import annotations

import argparse
import time

import numpy as np

from roboinfant.cli.common import say
from roboinfant.cli.errors import CliError, at_least, positive


def _load_babyhood(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(coeffs, pmvf) of a babyhood model file; CliError naming it."""
    from roboinfant.lab.youth_runs import load_babyhood
    try:
        return load_babyhood(path)
    except ValueError as exc:
        raise CliError(f"--model {exc}") from None


def cmd_train_avoid(args: argparse.Namespace) -> int:
    """Q-learn obstacle tracking in the geometric world, derive avoidance, write youth.npz."""
    from roboinfant.lab import youth_runs
    from roboinfant.learner import avoid
    from roboinfant.learner.pursuit import PursuitConfig
    from roboinfant.runtime import config as cfgmod
    for flag, value in (("--env", args.env), ("--compare-uniform", args.compare_uniform or None),
                        ("--study", args.study)):
        if value is not None:
            raise CliError(f"{flag}: a flag of `train pursuit`, not of `train avoid`")
    try:  # every learning flag given applies to obstacle tracking, on its own defaults
        t_cfg = avoid.tracking_config(**cfgmod.given(PursuitConfig, args))
        t_cfg.validate()
        t = youth_runs.train_avoid(t_cfg, args.model or "sensorimotor.npz",
                                   args.pursuit or "pursuit.npz", args.output, args.figure,
                                   args.switch_px, say)
    except (ValueError, TypeError) as exc:
        raise CliError(str(exc)) from None
    print(f"TRAIN task=avoid steps={t.steps} seconds={t.seconds:.2f} "
          f"tracking_success={t.tracking_success:.3f}")
    return 0


def cmd_train_detour(args: argparse.Namespace) -> int:
    """Q-learn the detour over the obstacle memory in graded geometric youth rooms and add it
    to the youth policy file (-o); the TRAIN line."""
    from roboinfant.lab import youth_runs
    from roboinfant.learner.pursuit import PursuitConfig
    from roboinfant.runtime import config as cfgmod
    given = cfgmod.given(PursuitConfig, args)
    wrong = sorted(set(given) - {"seed", "envs"})
    if wrong or args.model or args.pursuit or args.switch_px is not None or args.study:
        raise CliError("train detour takes -o YOUTH.npz, --detour-episodes, --envs and --seed "
                       f"(not {', '.join(wrong) or 'the avoid flags'})")
    try:
        t = youth_runs.train_detour(args.output, args.detour_episodes, given.get("envs"),
                                    given.get("seed", 0), args.env or "youth", say)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    print(f"TRAIN task=detour episodes={t.episodes} seconds={t.seconds:.2f} "
          f"top_grade={t.top_grade} last_success={t.last_success:.3f}")
    return 0


def numbers_line(numbers: dict[str, float]) -> str:
    """A mode's numbers as the YOUTH lines print them."""
    def one(k: str, v: float) -> str:
        if k == "median_frames":
            return "nan" if v != v else f"{v:.0f}"
        return f"{v:.2f}" if k == "random_excursion_m" else f"{v:.3f}"
    return " ".join(f"{k}={one(k, v)}" for k, v in numbers.items())


def cmd_eval_youth(args: argparse.Namespace) -> int:
    """The coordinated robot beside the paper's rule, pursuit alone and random on seeded
    rooms; the YOUTH line (a success: a contact in an episode with no collision)."""
    from roboinfant.cli.common import on_bus, world_of
    from roboinfant.lab import youth_runs
    world = world_of(args)
    bus = world in ("bus", "local")
    if bus and args.figures:
        raise CliError(f"--figures: drawn in one process; leave out --{world}")
    if world == "local" and args.record:
        raise CliError("--record: the local bus has no recorder; use --bus")
    if args.planner and world != "geometric":
        raise CliError("--planner: it reads the geometric world's true state; leave out "
                       f"--{world}")

    def run(log=None) -> youth_runs.YouthEval:
        return youth_runs.evaluate_youth(
            args.policy, args.episodes, args.env, args.seed, world, args.model, args.baseline,
            args.reference, args.learned, args.planner, args.figures, args.switch_px,
            args.listen, log, args.record)
    try:
        ev = on_bus(args, run) if bus else run()
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.list:
        for i, e in enumerate(ev.episodes):
            print(episode_line(i, e))
    for mode, o in ev.outcomes.items():
        share = ("" if o.avoid_share != o.avoid_share else
                 f", avoidance in control {100 * o.avoid_share:.0f} % of decisions")
        far = ("" if o.excursion is None else
               f", median excursion {100 * float(np.median(o.excursion)):.0f} cm")
        print(f"{mode:>9}: {numbers_line(youth_runs.counted(o))}{share}{far}")
    for path in ev.figures:
        print(f"figure: {path}")
    seeds = ev.seeds
    print(f"({args.episodes} seeded rooms of {args.env}, seeds {seeds[0]}..{seeds[-1]}, "
          f"{ev.seconds:.0f} s)")
    youth_o = ev.outcomes["youth"]
    if youth_o.paths and any(youth_o.paths):  # through pixels or the geometric world
        print("FAILURES " + " ".join(f"{k}={v}" for k, v in youth_runs.failures(youth_o).items())
              + f" episodes={args.episodes} world={world}")
    print(f"YOUTH {numbers_line(ev.numbers())} episodes={args.episodes} world={world}")
    if args.reference:
        print(f"YOUTH_REFERENCE {numbers_line(youth_runs.counted(ev.outcomes['reference']))} "
              f"episodes={args.episodes} world={world}")
    if ev.planner is not None:
        print(f"YOUTH_PLANNER {numbers_line(youth_runs.counted(ev.planner))} "
              f"episodes={args.episodes} world={world}")
    return 0


def episode_line(i: int, e) -> str:
    """A room's EPISODE line: the digest of its actions, frame by frame (the bus must give the
    pixel run's whole sequence); a frame world_sim stepped without its command says held=."""
    return (f"EPISODE {i} room={e.room} success={int(e.success)} contact={int(e.contact)} "
            f"collided={int(e.collided)} frames={e.frames} actions={e.actions}"
            + (f" held={e.held}" if e.held else ""))


def cmd_eval_detection(args: argparse.Namespace) -> int:
    """Obstacle detection through pixels against the renderer's labels (§4.3(a)): windows'
    precision and recall by distance, the memory's hold on the obstacle in the footprint's
    path, the floor sightings' distance error; the DETECTION line."""
    from roboinfant.lab.detection_studies import detection_study
    if not args.model:
        raise CliError("eval detection needs --model sensorimotor.npz (the expected flow)")
    _load_babyhood(args.model)
    env = args.env or "obstacles"
    seeds = list(range(args.seed, args.seed + args.episodes))
    t0 = time.perf_counter()
    try:
        r = detection_study(args.model, seeds, frames=120, env=env)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    for band, (recall, n) in r["bands"].items():
        print(f"  recall {band:>9}: {recall:.2f} of {n} windows on obstacles")
    print(f"({len(seeds)} seeded rooms of {env}, seeds {seeds[0]}..{seeds[-1]}, 120 frames "
          f"each, {time.perf_counter() - t0:.0f} s)")
    print(f"DETECTION precision={r['precision']:.3f} recall={r['recall']:.3f} "
          f"recall_near={r['bands']['<0.4 m'][0]:.3f} path_found={r['path_found']:.3f} "
          f"path_decisions={r['path_decisions']} floor_error={r['floor_error']:.3f} "
          f"sightings={r['sightings']} rooms={len(seeds)} env={env}")
    return 0


def add_parsers(train: argparse.ArgumentParser, evaluate: argparse.ArgumentParser) -> None:
    """The youth flags of `train` and `eval` (their task argument selects them)."""
    from roboinfant.learner.settings import YouthConfig
    train.add_argument("--model", default=None,
                       help="babyhood's model: the trainer's worlds move and see as it learned "
                            "(pursuit: without it, as the designer drew the robot); avoid: its "
                            "(a1, a2) give the categories too (default sensorimotor.npz)")
    train.add_argument("--pursuit", default=None,
                       help="avoid: the pursuit policy the youth policy file carries "
                            "(default pursuit.npz)")
    train.add_argument("--detour-episodes", type=at_least(1), default=4000,
                       help="detour: graded rooms to learn the detour in")
    train.add_argument("--switch-px", type=positive, default=None,
                       help="avoid: the switching condition's box width, px (default "
                            f"{YouthConfig().switch_px:g})")
    evaluate.add_argument("--model", default=None,
                          help="youth --pixels, detection: babyhood's model for obstacle "
                               "detection")
    evaluate.add_argument("--figures", default=None, metavar="DIR",
                          help="youth: write top-view figures here")
    evaluate.add_argument("--learned", action=argparse.BooleanOptionalAction, default=True,
                          help="youth: with the yardsticks, also the learned detour when the "
                               "policy holds one (`train detour`)")
    evaluate.add_argument("--reference", action="store_true",
                          help="youth: also run the hand-made avoidance over the same "
                               "observations (a yardstick, not the paper's rule)")
    evaluate.add_argument("--planner", action="store_true",
                          help="youth: also run a planner that knows the room (the true "
                               "state; how solvable the rooms are, not a behaviour)")
    evaluate.add_argument("--switch-px", type=positive, default=None,
                          help="youth: override the policy's switching width, px")

"""`roboinfant train avoid` and `roboinfant eval youth` (§4.3(b), §5)."""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from roboinfant import egomotion, npzfile
from roboinfant.cli.errors import CliError, at_least, positive


def _load_babyhood(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(coeffs, pmvf) of a babyhood model file; CliError naming it."""
    if not os.path.isfile(path):
        raise CliError(f"--model {path}: no such file (make it with `roboinfant babyhood fit`)")
    try:
        z = npzfile.read_arrays(path, ("coeffs", "pmvf"), "sensorimotor model")
    except ValueError as exc:
        raise CliError(f"--model {exc}") from None
    coeffs, pmvf = z["coeffs"], z["pmvf"]
    if coeffs.shape[0] != 25 or coeffs.shape[1] < 2 or not np.isfinite(coeffs).all():
        raise CliError(f"--model {path}: coefficients of shape {coeffs.shape}, want (25, 2)")
    return coeffs, pmvf


def cmd_train_avoid(args: argparse.Namespace) -> int:
    """Q-learn obstacle tracking in the geometric world, derive avoidance, write youth.npz."""
    from roboinfant import config as cfgmod
    from roboinfant.lab import avoid_training, childhood, pursuit_training, youth_figures
    from roboinfant.learner import avoid, policy_file, pursuit, youth
    from roboinfant.learner.pursuit import PursuitConfig
    from roboinfant.world_sim.geometric import GeometricWorld
    for flag, value in (("--env", args.env), ("--compare-uniform", args.compare_uniform or None),
                        ("--study", args.study)):
        if value is not None:
            raise CliError(f"{flag}: a flag of `train pursuit`, not of `train avoid`")
    try:  # every learning flag given applies to obstacle tracking, on its own defaults
        t_cfg = avoid.tracking_config(**cfgmod.given(PursuitConfig, args))
        t_cfg.validate()
    except (ValueError, TypeError) as exc:
        raise CliError(str(exc)) from None
    coeffs, _ = _load_babyhood(args.model or "sensorimotor.npz")
    pursuit_file = args.pursuit or "pursuit.npz"
    try:
        q_p, p_cfg = policy_file.load_policy(pursuit_file)
    except ValueError as exc:
        raise CliError(f"--pursuit {exc}") from None
    table = childhood.wheel_table()

    def make(n: int) -> avoid_training.ObstacleTask:
        return avoid_training.ObstacleTask(GeometricWorld(n, table, noise_px=t_cfg.noise_px,
                                                 seed=t_cfg.seed + n), seed=t_cfg.seed + n)

    print(f"training obstacle tracking (as pursuit, §4.3(b)) for {t_cfg.total_steps} steps in "
          f"{t_cfg.envs} geometric worlds", flush=True)
    t0 = time.perf_counter()
    visits = np.zeros((pursuit.N_STATES, 25), np.int64)
    q_t, curve = pursuit_training.train(t_cfg, make, childhood.progress_bar(t_cfg.total_steps),
                                        visits)
    secs = time.perf_counter() - t0
    ycfg = youth.YouthConfig() if args.switch_px is None else youth.YouthConfig(
        switch_px=args.switch_px)
    try:
        geometry = egomotion.from_model(args.model or "sensorimotor.npz")
    except ValueError as exc:
        raise CliError(f"--model {exc}") from None
    print(f"floor geometry from babyhood's pmvfs: focal {geometry.focal:.0f} px, tilt "
          f"{np.degrees(geometry.tilt):.1f} deg, fit rms {geometry.rms:.2f} px")
    policy = youth.YouthPolicy.build(q_p, p_cfg, q_t, t_cfg, coeffs, ycfg, visits, geometry)
    print(f"obstacle tracking tried {100 * (visits > 0).mean():.0f} % of the (state, action) "
          f"pairs; the avoidance rule reads those with >= {avoid.MIN_VISITS} updates")
    youth.save(args.output, policy)
    base = os.path.splitext(args.output)[0]
    curve_png = args.figure or base + "_curve.png"
    childhood.curve_figure(curve_png, {"obstacle tracking": curve})
    fig = youth_figures.fig12a(base + "_fig12a_categories.png", coeffs, policy.labels)
    sizes = np.bincount(policy.labels, minlength=4).tolist()
    print(f"action categories (k-means of (a1, a2)): sizes {sizes}; figure {fig}")
    print(f"youth policy written to {args.output}; learning curve {curve_png}")
    print(f"TRAIN task=avoid steps={curve.steps[-1]} seconds={secs:.2f} "
          f"tracking_success={max(curve.success):.3f}")
    return 0


def frames_bar(total: int, what: str):
    """A progress bar on stderr (a terminal only: none in logs and pipes), counting frames."""
    from tqdm import tqdm
    return tqdm(total=total, desc=what, unit="frame", unit_scale=True, disable=None,
                leave=False, file=sys.stderr)


def cmd_train_detour(args: argparse.Namespace) -> int:
    """Q-learn the detour over the obstacle memory in graded geometric youth rooms and add it
    to the youth policy file (-o); the TRAIN line."""
    from roboinfant import config as cfgmod
    from roboinfant.lab import childhood, detour_training
    from roboinfant.lab.inprocess import GeometricYouth, geometric_youth
    from roboinfant.learner import youth
    from roboinfant.learner.detour_learning import DetourLearningConfig
    from roboinfant.learner.pursuit import PursuitConfig
    from roboinfant.world_sim import envs, layouts
    given = cfgmod.given(PursuitConfig, args)
    wrong = sorted(set(given) - {"seed", "envs"})
    if wrong or args.model or args.pursuit or args.switch_px is not None or args.study:
        raise CliError("train detour takes -o YOUTH.npz, --detour-episodes, --envs and --seed "
                       f"(not {', '.join(wrong) or 'the avoid flags'})")
    try:
        cfg = DetourLearningConfig(episodes=args.detour_episodes,
                                   envs=given.get("envs", DetourLearningConfig.envs),
                                   seed=given.get("seed", 0))
        cfg.validate()
        policy = youth.load(args.output)
        env = envs.load(args.env or "youth")
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if policy.geometry is None:
        raise CliError(f"-o {args.output}: holds no floor geometry (an older file); train it "
                       "again with `roboinfant train avoid`")
    if env.target_spec() is None or env.layout != "youth":
        raise CliError(f"--env {env.name}: the parents grade youth rooms (youth, youth-moving)")
    rooms = geometric_youth(args.env or "youth", childhood.wheel_table())

    def make(seeds: list[int], grade: int) -> GeometricYouth:
        return GeometricYouth(rooms(seeds, grade), policy.geometry, seed=seeds[0])

    from tqdm import tqdm
    bar = tqdm(total=cfg.episodes, desc="train detour", unit="room", disable=None, leave=False,
               file=sys.stderr)

    def show(b) -> None:
        bar.update(b.rooms)
        bar.write(f"  grade {b.grade}: clean success {b.success:.2f}, collisions "
                  f"{b.collisions:.2f}, exploring {b.epsilon:.2f}", file=sys.stdout)
        sys.stdout.flush()  # a log sees each batch as it ends
    print(f"training the detour (Q-learning over the memory state) in {cfg.episodes} graded "
          f"rooms of {env.name}, {cfg.envs} at a time", flush=True)
    t0 = time.perf_counter()
    with bar:
        q, batches = detour_training.train(make, policy, cfg, len(layouts.GRADE_OFFSETS), show)
    secs = time.perf_counter() - t0
    policy.detour_q = q
    youth.save(args.output, policy)
    top = max(b.grade for b in batches)
    print(f"learned detour written to {args.output}")
    print(f"TRAIN task=detour episodes={cfg.episodes} seconds={secs:.2f} top_grade={top} "
          f"last_success={batches[-1].success:.3f}")
    return 0


def _line(o) -> str:
    """One mode's numbers as a user counts them."""
    med = o.median_frames()
    return (f"success={o.success.mean():.3f} contacts={o.contact.mean():.3f} "
            f"collisions={o.collided.mean():.3f} "
            f"median_frames={'nan' if med != med else f'{med:.0f}'}")


def cmd_eval_youth(args: argparse.Namespace) -> int:
    """The coordinated robot beside the paper's rule, pursuit alone and random on seeded
    rooms; the YOUTH line (a success: a contact in an episode with no collision)."""
    from roboinfant.lab import childhood, youth_figures
    from roboinfant.lab.inprocess import GeometricYouth, PixelYouth, geometric_youth
    from roboinfant.learner import youth
    from roboinfant.world_sim import envs, layouts
    try:
        policy = youth.load(args.policy)
        env = envs.load(args.env)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.switch_px is not None:
        policy.cfg.switch_px = args.switch_px
    if env.target == "none":
        raise CliError(f"--env {args.env}: has no ball")
    if policy.geometry is None:
        raise CliError(f"--policy {args.policy}: holds no floor geometry (an older file); "
                       "train it again with `roboinfant train avoid`")
    table = childhood.wheel_table()
    seeds = list(range(args.seed, args.seed + args.episodes))
    bus = getattr(args, "bus", False)
    if bus and args.pixels:
        raise CliError("--bus and --pixels: choose one (the bus runs the pixel pipeline)")
    if bus and args.figures:
        raise CliError("--figures: drawn in one process; leave out --bus")
    if args.planner and (bus or args.pixels):
        raise CliError("--planner: it reads the geometric world's true state; leave out "
                       f"--{'bus' if bus else 'pixels'}")
    if args.pixels or bus:
        if not args.model:
            raise CliError(f"--{'bus' if bus else 'pixels'} needs --model sensorimotor.npz (the "
                           "tracker's expected flow)")
        _load_babyhood(args.model)

        def make(s: list[int]) -> PixelYouth:
            try:
                return PixelYouth(s, table, args.env, args.model)
            except ValueError as exc:
                raise CliError(str(exc)) from None
    else:
        rooms = geometric_youth(args.env, table)

        def make(s: list[int]) -> GeometricYouth:
            return GeometricYouth(rooms(s), policy.geometry)
    t0 = time.perf_counter()
    modes = youth.modes_of(policy, bus, args.baseline, args.reference, args.learned)
    with frames_bar(len(modes) * len(seeds) * policy.cfg.max_steps,
                    f"eval youth ({', '.join(modes)})") as bar:
        out = youth.evaluate(make, policy, seeds, policy.cfg.max_steps, seed=args.seed,
                             reference=args.reference, skip_youth=bus, baseline=args.baseline,
                             progress=bar.update, learned=args.learned)
    if bus:
        out["youth"] = _bus_youth(args, policy, seeds)
    world = "bus" if bus else "pixels" if args.pixels else "geometric"
    if args.list:
        y = out["youth"]
        held = getattr(y, "held", None) or [0] * len(seeds)
        for i, s in enumerate(seeds):
            # the digest of the episode's actions, frame by frame: the bus must give the pixel
            # run's whole sequence; a frame world_sim stepped without its command says held=
            acts = youth.digest(y.actions[i]) if y.actions is not None else "-"
            print(f"EPISODE {i} room={s} success={int(y.success[i])} contact={int(y.contact[i])} "
                  f"collided={int(y.collided[i])} frames={int(y.steps[i])} actions={acts}"
                  + (f" held={held[i]}" if held[i] else ""))
    for mode, o in out.items():
        share = ("" if o.avoid_share != o.avoid_share else
                 f", avoidance in control {100 * o.avoid_share:.0f} % of decisions")
        far = ("" if o.excursion is None else
               f", median excursion {100 * float(np.median(o.excursion)):.0f} cm")
        print(f"{mode:>9}: {_line(o)}{share}{far}")
    if args.figures:
        d = youth_figures.ensure_dir(args.figures)
        drawn = [layouts.draw(env, s) for s in seeds[:4]]
        y4 = out["youth"]
        youth_figures.top_views(os.path.join(d, "fig13_coordinated.png"),
                                "Fig. 13: coordinated (thick: the detour; rings: the memory) vs "
                                "pursuit alone", drawn,
                                {"youth": y4.paths[:4], "pursuit only": out["pursuit"].paths[:4]},
                                held={"youth": (y4.active or [])[:4]},
                                remembered=(y4.remembered or [])[:4])
        print(f"figure: {os.path.join(d, 'fig13_coordinated.png')}")
        avoiding = youth.run(GeometricYouth(geometric_youth(args.env, table)(seeds[:4]),
                                            policy.geometry), policy, "avoid",
                             policy.cfg.max_steps, seed=args.seed)
        youth_figures.top_views(os.path.join(d, "fig12b_avoidance.png"),
                                "Fig. 12(b): §4.3(b)'s avoidance whenever an obstacle is seen "
                                "(thick: in control)", drawn, {"avoidance": avoiding.paths},
                                held={"avoidance": avoiding.active or []})
        print(f"figure: {os.path.join(d, 'fig12b_avoidance.png')}")
        if args.model:
            print(f"figure: {fig11_from_pixels(d, args, table, seeds[0], policy)}")
    y = out["youth"]
    p, q, r = out.get("pursuit"), out.get("paper"), out.get("random")
    learned = out.get("learned")

    def mean(o, what: str) -> float:  # a yardstick not run this time says nan, not 0
        return float("nan") if o is None else float(getattr(o, what).mean())
    print(f"({args.episodes} seeded rooms of {args.env}, seeds {seeds[0]}..{seeds[-1]}, "
          f"{time.perf_counter() - t0:.0f} s)")
    r_far = (float(np.median(r.excursion)) if r is not None and r.excursion is not None
             else float("nan"))
    print(f"YOUTH {_line(y)} paper_success={mean(q, 'success'):.3f} "
          f"paper_collisions={mean(q, 'collided'):.3f} "
          f"pursuit_only_success={mean(p, 'success'):.3f} "
          f"pursuit_only_collisions={mean(p, 'collided'):.3f} "
          f"learned_success={mean(learned, 'success'):.3f} "
          f"learned_collisions={mean(learned, 'collided'):.3f} "
          f"random_success={mean(r, 'success'):.3f} random_excursion_m={r_far:.2f} "
          f"episodes={args.episodes} world={world}")
    if args.reference:
        print(f"YOUTH_REFERENCE {_line(out['reference'])} episodes={args.episodes} world={world}")
    if args.planner:
        from roboinfant.world_sim import planner
        ok, hit, frames = planner.run(geometric_youth(args.env, table)(seeds),
                                      policy.cfg.max_steps, policy.pursuit_cfg.frames_per_action)
        plan = youth.Outcome(ok, hit, frames, float("nan"), [])
        print(f"YOUTH_PLANNER {_line(plan)} episodes={args.episodes} world={world}")
    return 0


def cmd_eval_detection(args: argparse.Namespace) -> int:
    """Obstacle detection through pixels against the renderer's labels (§4.3(a)): windows'
    precision and recall by distance, the memory's hold on the obstacle in the footprint's
    path, the floor sightings' distance error; the DETECTION line."""
    from roboinfant.lab.inprocess import detection_study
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


def _bus_youth(args: argparse.Namespace, policy, seeds: list[int]):
    """The coordinated behaviour's episodes through the five processes (`up youth`)."""
    import numpy as np

    from roboinfant.cli.common import on_bus
    from roboinfant.lab import bus_eval
    from roboinfant.learner import youth
    eps = on_bus(args, lambda log: bus_eval.run_youth(
        os.path.abspath(args.policy), os.path.abspath(args.model), seeds, args.env,
        policy.cfg.max_steps, args.listen, log, timeout=60 + 40 * len(seeds),
        record=args.record))
    got = [e.outcome(policy.cfg.max_steps) for e in eps]
    out = youth.Outcome(np.array([g[0] for g in got], bool), np.array([g[1] for g in got], bool),
                        np.array([g[2] for g in got]), float("nan"), [[] for _ in got],
                        actions=[e.actions[:g[2]] for e, g in zip(eps, got, strict=True)])
    out.held = [e.held for e in eps]  # type: ignore[attr-defined]
    return out


def fig11_from_pixels(d: str, args: argparse.Namespace, table: np.ndarray, seed: int,
                      policy) -> str:
    """Fig. 11: a frame of the pixel pipeline, pursuing in a room, with its candidates."""
    from roboinfant.lab import youth_figures
    from roboinfant.lab.inprocess import PixelYouth
    from roboinfant.learner import pursuit
    world = PixelYouth([seed], table, args.env, args.model)
    trk = pursuit.Tracker(1, policy.pursuit_cfg.width)
    rng = np.random.default_rng(seed)
    best = (0, None)
    for k in range(120):
        if k % policy.pursuit_cfg.frames_per_action == 0:
            ob = world.observe()
            a = pursuit.greedy(policy.q_pursuit,
                               trk.state(policy.pursuit_cfg, ob.found, ob.x, ob.size), rng)
            trk.prev_action = a
        world.step(a)
        c = world.cands[0]
        if c.flagged.sum() > best[0]:
            best = (int(c.flagged.sum()), (world.images[0].copy(), c.boxes.copy(),
                                           world.detectors[0].centers[c.flagged]))
        if world.touching()[0] or world.worlds[0].state.collisions:
            break
    image, boxes, centres = best[1] if best[1] is not None else (world.images[0], np.zeros(
        (0, 4)), np.zeros((0, 2)))
    return youth_figures.fig11(os.path.join(d, "fig11_obstacle_candidates.png"), image, boxes,
                               centres)


def add_parsers(train: argparse.ArgumentParser, evaluate: argparse.ArgumentParser) -> None:
    """The youth flags of `train` and `eval` (their task argument selects them)."""
    from roboinfant.learner.youth import YouthConfig
    train.add_argument("--model", default=None,
                       help="avoid: babyhood's model (its (a1, a2) give the categories; "
                            "default sensorimotor.npz)")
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

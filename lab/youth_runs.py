"""Youth's jobs as functions that return what they measured (§4.3, §5): obstacle tracking
trained and avoidance derived, the learned detour trained, and the coordinated robot evaluated
beside its yardsticks. The command line prints their results; the bring-up reads them."""

from __future__ import annotations

import dataclasses
import io
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from roboinfant.lab.childhood_runs import Say, quiet
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.messages import npzfile
from roboinfant.science import egomotion


def load_babyhood(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(coeffs, pmvf) of a babyhood model file; ValueError naming it."""
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such file (make it with `roboinfant babyhood fit`)")
    z = npzfile.read_arrays(path, ("coeffs", "pmvf"), "sensorimotor model")
    coeffs, pmvf = z["coeffs"], z["pmvf"]
    if coeffs.shape[0] != 25 or coeffs.shape[1] < 2 or not np.isfinite(coeffs).all():
        raise ValueError(f"{path}: coefficients of shape {coeffs.shape}, want (25, 2)")
    return coeffs, pmvf


def frames_bar(total: int, what: str):
    """A progress bar on stderr (a terminal only: none in logs and pipes), counting frames."""
    from tqdm import tqdm
    return tqdm(total=total, desc=what, unit="frame", unit_scale=True, disable=None,
                leave=False, file=sys.stderr)


@dataclass(frozen=True)
class AvoidTraining:
    """What `train avoid` measured and wrote."""

    steps: int
    seconds: float
    tracking_success: float
    curve: str  # the learning curve's figure
    categories: str  # Fig. 12(a)'s figure


def train_avoid(t_cfg: PursuitConfig, model: str, pursuit_file: str, output: str,
                figure: str | None = None, switch_px: float | None = None,
                say: Say = quiet, max_steps: int | None = None) -> AvoidTraining:
    """Q-learn obstacle tracking in the geometric world as pursuit is learned (§4.3(b)), derive
    avoidance from babyhood's four action categories, write the youth policy file; ValueError
    naming a bad input file (``--model``, ``--pursuit``)."""
    from roboinfant.lab import (
        avoid_training,
        childhood,
        pursuit_training,
        self_model,
        youth_figures,
    )
    from roboinfant.learner import avoid, policy_file, pursuit, youth
    try:
        coeffs, _ = load_babyhood(model)
        geometry = egomotion.from_model(model)
    except ValueError as exc:
        raise ValueError(f"--model {exc}") from None
    try:
        q_p, p_cfg = policy_file.load_policy(pursuit_file)
        # the bumper's reach childhood learned travels with the geometry (nan: the drawing's)
        geometry = dataclasses.replace(geometry, reach=policy_file.load_reach(pursuit_file))
    except ValueError as exc:
        raise ValueError(f"--pursuit {exc}") from None
    body = self_model.learned(geometry, where=f"babyhood's model {model}")

    def make(n: int) -> avoid_training.ObstacleTask:
        return avoid_training.ObstacleTask(body.world(n, noise_px=t_cfg.noise_px,
                                                      seed=t_cfg.seed + n),
                                           seed=t_cfg.seed + n)

    say(f"training obstacle tracking (as pursuit, §4.3(b)) for {t_cfg.total_steps} steps in "
        f"{t_cfg.envs} geometric worlds, moving as {self_model.describe(body)}")
    t0 = time.perf_counter()
    visits = np.zeros((pursuit.N_STATES, 25), np.int64)
    q_t, curve = pursuit_training.train(t_cfg, make, childhood.progress_bar(t_cfg.total_steps),
                                        visits)
    secs = time.perf_counter() - t0
    ycfg = youth.YouthConfig()
    if switch_px is not None:
        ycfg.switch_px = switch_px
    if max_steps is not None:  # the youth episodes' length the policy file carries
        ycfg.max_steps = max_steps
    ycfg.validate()
    say(f"floor geometry from babyhood's pmvfs: focal {geometry.focal:.0f} px, tilt "
        f"{np.degrees(geometry.tilt):.1f} deg, fit rms {geometry.rms:.2f} px")
    policy = youth.YouthPolicy.build(q_p, p_cfg, q_t, t_cfg, coeffs, ycfg, visits, geometry)
    say(f"obstacle tracking tried {100 * (visits > 0).mean():.0f} % of the (state, action) "
        f"pairs; the avoidance rule reads those with >= {avoid.MIN_VISITS} updates")
    youth.save(output, policy)
    base = os.path.splitext(output)[0]
    curve_png = figure or base + "_curve.png"
    childhood.curve_figure(curve_png, {"obstacle tracking": curve})
    fig = youth_figures.fig12a(base + "_fig12a_categories.png", coeffs, policy.labels)
    sizes = np.bincount(policy.labels, minlength=4).tolist()
    say(f"action categories (k-means of (a1, a2)): sizes {sizes}; figure {fig}")
    say(f"youth policy written to {output}; learning curve {curve_png}")
    return AvoidTraining(int(curve.steps[-1]), secs, float(max(curve.success)), curve_png, fig)


@dataclass(frozen=True)
class DetourTraining:
    """What `train detour` measured."""

    episodes: int
    seconds: float
    top_grade: int  # the hardest grade of room the parents reached
    last_success: float


def train_detour(output: str, episodes: int, envs_at_once: int | None, seed: int,
                 env_name: str = "youth", say: Say = quiet) -> DetourTraining:
    """Q-learn the detour over the obstacle memory in graded geometric youth rooms and add it
    to the youth policy file ``output``; ValueError on a bad file, room or setting."""
    from tqdm import tqdm

    from roboinfant.lab import detour_training, self_model
    from roboinfant.lab.geometric_youth import GeometricYouth, geometric_youth
    from roboinfant.learner import youth
    from roboinfant.learner.detour_learning import DetourLearningConfig
    from roboinfant.world_sim import envs, layouts
    cfg = DetourLearningConfig(episodes=episodes,
                               envs=DetourLearningConfig.envs if envs_at_once is None
                               else envs_at_once, seed=seed)
    cfg.validate()
    policy = youth.load(output)
    env = envs.load(env_name)
    if policy.geometry is None:
        raise ValueError(f"-o {output}: holds no floor geometry (an older file); train it "
                         "again with `roboinfant train avoid`")
    if env.target_spec() is None or env.layout != "youth":
        raise ValueError(f"--env {env.name}: the parents grade youth rooms (youth, "
                         "youth-moving)")
    body = self_model.learned(policy.geometry, where=f"the floor geometry of {output}")
    rooms = geometric_youth(env_name, body)  # the rooms, moving as the robot learned it moves

    def make(seeds: list[int], grade: int) -> GeometricYouth:
        return GeometricYouth(rooms(seeds, grade), policy.geometry, seed=seeds[0])

    bar = tqdm(total=cfg.episodes, desc="train detour", unit="room", disable=None, leave=False,
               file=sys.stderr)

    def show(b) -> None:
        bar.update(b.rooms)
        with tqdm.external_write_mode(file=sys.stderr):  # above the bar, not through it
            say(f"  grade {b.grade}: clean success {b.success:.2f}, collisions "
                f"{b.collisions:.2f}, exploring {b.epsilon:.2f}")
    say(f"training the detour (Q-learning over the memory state) in {cfg.episodes} graded "
        f"rooms of {env.name}, {cfg.envs} at a time")
    t0 = time.perf_counter()
    with bar:
        q, batches = detour_training.train(make, policy, cfg, len(layouts.GRADE_OFFSETS), show)
    secs = time.perf_counter() - t0
    policy.detour_q = q
    youth.save(output, policy)
    say(f"learned detour written to {output}")
    return DetourTraining(cfg.episodes, secs, max(b.grade for b in batches),
                          float(batches[-1].success))


@dataclass(frozen=True)
class YouthEpisode:
    """One room's outcome for the coordinated robot."""

    room: int
    success: bool  # a contact in an episode with no collision
    contact: bool
    collided: bool
    frames: int
    actions: str  # the digest of its actions, frame by frame ("-": not kept)
    held: int = 0  # frames world_sim stepped without their command (bus only)


@dataclass
class YouthEval:
    """The coordinated robot and its yardsticks on the same seeded rooms (youth.Outcome
    each), a planner's where one ran, and the figures drawn."""

    world: str
    env: str
    seeds: list[int]
    outcomes: dict  # mode -> youth.Outcome
    episodes: list[YouthEpisode]
    seconds: float
    planner: object | None = None  # youth.Outcome of the planner that knows the room
    figures: list[str] = field(default_factory=list)

    def mean(self, mode: str, what: str) -> float:
        """A mode's mean of ``success``, ``contact`` or ``collided`` (nan: not run)."""
        o = self.outcomes.get(mode)
        return float("nan") if o is None else float(getattr(o, what).mean())

    def numbers(self) -> dict[str, float]:
        """The coordinated robot's numbers as a user counts them, then each yardstick's (nan:
        not run): the YOUTH line's."""
        d = counted(self.outcomes["youth"])
        for mode, name in (("paper", "paper"), ("pursuit", "pursuit_only"),
                           ("learned", "learned")):
            d[f"{name}_success"] = self.mean(mode, "success")
            d[f"{name}_collisions"] = self.mean(mode, "collided")
        d["random_success"] = self.mean("random", "success")
        r = self.outcomes.get("random")
        d["random_excursion_m"] = (float(np.median(r.excursion))
                                   if r is not None and r.excursion is not None else float("nan"))
        return d


FAILURES = ("collided", "detour_never_ends", "circling", "wandering")
TAIL = 50  # decisions (200 frames) at an episode's end that say how it failed


def failure(o, i: int, tail: int = TAIL, radius: float = 0.3) -> str | None:
    """How episode ``i`` of an Outcome failed (None: it succeeded): ``collided``; else a
    timeout whose last ``tail`` decisions had avoidance in control most of the time
    (``detour_never_ends``), stayed within ``radius`` m of their centre (``circling``: turning
    in place or round a small loop), or went elsewhere without reaching the ball
    (``wandering``). Evaluation only: it reads the true path."""
    if o.contact[i] and not o.collided[i]:
        return None
    if o.collided[i]:
        return "collided"
    held = list(o.active[i])[-tail:] if o.active is not None else []
    if held and sum(held) >= 0.6 * len(held):
        return "detour_never_ends"
    path = np.asarray(o.paths[i][-tail:], float).reshape(-1, 2)
    if len(path) and np.hypot(*(path - path.mean(axis=0)).T).max() <= radius:
        return "circling"
    return "wandering"


def failures(o) -> dict[str, int]:
    """Each failure class's count over an Outcome's episodes (``failure``)."""
    found = [failure(o, i) for i in range(len(o.steps))]
    return {k: sum(f == k for f in found) for k in FAILURES}


def counted(o) -> dict[str, float]:
    """One mode's numbers: success (a contact in an episode with no collision), contacts,
    collisions and the median frames of the successes."""
    return {"success": float(o.success.mean()), "contacts": float(o.contact.mean()),
            "collisions": float(o.collided.mean()), "median_frames": float(o.median_frames())}


def evaluate_youth(policy_file: str, episodes: int, env_name: str, seed: int,
                   world: str = "geometric", model: str | None = None, baseline: bool = True,
                   reference: bool = False, learned: bool = True, planner: bool = False,
                   figures: str | None = None, switch_px: float | None = None,
                   listen: str = "", log: io.TextIOBase | None = None,
                   record: str | None = None) -> YouthEval:
    """The coordinated robot (§5) beside the paper's rule, pursuit alone and random on seeded
    rooms, in the geometric world, through pixels or on the bus; ValueError on a bad input,
    RuntimeError when the bus run ends early."""
    from roboinfant.lab import childhood
    from roboinfant.lab.geometric_youth import GeometricYouth, geometric_youth
    from roboinfant.lab.pixel_youth import PixelYouth
    from roboinfant.learner import youth
    from roboinfant.world_sim import envs
    policy = youth.load(policy_file)
    env = envs.load(env_name)
    if switch_px is not None:
        policy.cfg.switch_px = switch_px
    if env.target == "none":
        raise ValueError(f"--env {env_name}: has no ball")
    if policy.geometry is None:
        raise ValueError(f"--policy {policy_file}: holds no floor geometry (an older file); "
                         "train it again with `roboinfant train avoid`")
    table = childhood.wheel_table()
    seeds = list(range(seed, seed + episodes))
    bus = world in ("bus", "local")  # the coordinated robot through the services' code
    if world != "geometric":
        if not model:
            raise ValueError(f"--{world} needs --model sensorimotor.npz (the tracker's "
                             "expected flow)")
        try:
            load_babyhood(model)
        except ValueError as exc:
            raise ValueError(f"--model {exc}") from None

        def make(s: list[int]) -> PixelYouth:
            return PixelYouth(s, table, env_name, model)
    else:
        rooms = geometric_youth(env_name)

        def make(s: list[int]) -> GeometricYouth:
            return GeometricYouth(rooms(s), policy.geometry)
    t0 = time.perf_counter()
    modes = youth.modes_of(policy, bus, baseline, reference, learned)
    with frames_bar(len(modes) * len(seeds) * policy.cfg.max_steps,
                    f"eval youth ({', '.join(modes)})") as bar:
        out = youth.evaluate(make, policy, seeds, policy.cfg.max_steps, seed=seed,
                             reference=reference, skip_youth=bus, baseline=baseline,
                             progress=bar.update, learned=learned)
    held = [0] * len(seeds)
    if bus:
        out["youth"], held = _bus_youth(policy_file, model, policy, seeds, env_name, listen,
                                        log or io.StringIO(), record, world == "local")
    y = out["youth"]
    eps = [YouthEpisode(s, bool(y.success[i]), bool(y.contact[i]), bool(y.collided[i]),
                        int(y.steps[i]),
                        youth.digest(y.actions[i]) if y.actions is not None else "-", held[i])
           for i, s in enumerate(seeds)]
    result = YouthEval(world, env_name, seeds, out, eps, 0.0)
    if figures:
        result.figures = _figures(figures, env, env_name, seeds, out, policy, model, table,
                                  seed)
    if planner:
        from roboinfant.world_sim import planner as truth
        ok, hit, frames = truth.run(geometric_youth(env_name)(seeds),
                                    policy.cfg.max_steps, policy.pursuit_cfg.frames_per_action)
        result.planner = youth.Outcome(ok, hit, frames, float("nan"), [])
    result.seconds = time.perf_counter() - t0
    return result


def _bus_youth(policy_file: str, model: str, policy, seeds: list[int], env: str, listen: str,
               log: io.TextIOBase, record: str | None, local: bool = False) -> tuple:
    """The coordinated behaviour's episodes through the five processes (`up youth`; ``local``:
    their code in this process, on the local bus), and each one's held frames."""
    from roboinfant.lab import bus_eval
    from roboinfant.learner import youth
    eps = bus_eval.run_youth(os.path.abspath(policy_file), os.path.abspath(model), seeds, env,
                             policy.cfg.max_steps, listen, log, timeout=60 + 40 * len(seeds),
                             record=record, local=local)
    got = [e.outcome(policy.cfg.max_steps) for e in eps]
    out = youth.Outcome(np.array([g[0] for g in got], bool), np.array([g[1] for g in got], bool),
                        np.array([g[2] for g in got]), float("nan"), [[] for _ in got],
                        actions=[e.actions[:g[2]] for e, g in zip(eps, got, strict=True)])
    return out, [e.held for e in eps]


def _figures(d: str, env, env_name: str, seeds: list[int], out: dict, policy,
             model: str | None, table: np.ndarray, seed: int) -> list[str]:
    """Figs. 13 and 12(b) in the geometric world, and Fig. 11 through pixels with a model."""
    from roboinfant.lab import youth_figures
    from roboinfant.lab.geometric_youth import GeometricYouth, geometric_youth
    from roboinfant.learner import youth
    from roboinfant.world_sim import layouts
    d = youth_figures.ensure_dir(d)
    drawn = [layouts.draw(env, s) for s in seeds[:4]]
    y4 = out["youth"]
    paths = [os.path.join(d, "fig13_coordinated.png"), os.path.join(d, "fig12b_avoidance.png")]
    # pursuit alone as the baseline ran it, or on the drawn rooms (--no-baseline ran none)
    alone = out["pursuit"] if "pursuit" in out else youth.run(
        GeometricYouth(geometric_youth(env_name)(seeds[:4]), policy.geometry), policy,
        "pursuit", policy.cfg.max_steps, seed=seed)
    youth_figures.top_views(paths[0], "Fig. 13: coordinated (thick: the detour; rings: the "
                            "memory) vs pursuit alone", drawn,
                            {"youth": y4.paths[:4], "pursuit only": alone.paths[:4]},
                            held={"youth": (y4.active or [])[:4]},
                            remembered=(y4.remembered or [])[:4])
    avoiding = youth.run(GeometricYouth(geometric_youth(env_name)(seeds[:4]),
                                        policy.geometry), policy, "avoid",
                         policy.cfg.max_steps, seed=seed)
    youth_figures.top_views(paths[1], "Fig. 12(b): §4.3(b)'s avoidance whenever an obstacle "
                            "is seen (thick: in control)", drawn, {"avoidance": avoiding.paths},
                            held={"avoidance": avoiding.active or []})
    if model:
        paths.append(fig11_from_pixels(d, env_name, model, table, seeds[0], policy))
    return paths


def fig11_from_pixels(d: str, env_name: str, model: str, table: np.ndarray, seed: int,
                      policy) -> str:
    """Fig. 11: a frame of the pixel pipeline, pursuing in a room, with its candidates."""
    from roboinfant.lab import youth_figures
    from roboinfant.lab.pixel_youth import PixelYouth
    from roboinfant.learner import pursuit
    world = PixelYouth([seed], table, env_name, model)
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
        if len(c.windows) > best[0]:  # the frame with the most windows flagged
            best = (len(c.windows), (world.images[0].copy(), c.boxes.copy(), c.windows.copy()))
        if world.touching()[0] or world.worlds[0].state.collisions:
            break
    image, boxes, centres = best[1] if best[1] is not None else (world.images[0], np.zeros(
        (0, 4)), np.zeros((0, 2)))
    return youth_figures.fig11(os.path.join(d, "fig11_obstacle_candidates.png"), image, boxes,
                               centres)

"""`roboinfant bringup`: the paper's procedure as one command, babyhood, childhood and youth, each
stage using only what the stage before it wrote, then a report.

Stages and their files (in the run directory):

- ``babyhood``: wandering on the bus, recorded (``babyhood.mcap``), then the fit
  (``sensorimotor.npz``, Figs. 5-7);
- ``childhood``: pursuit trained in the geometric world (``pursuit.npz``, LEM and uniform curves),
  evaluated through pixels and on the bus (``childhood.mcap``);
- ``avoid``: obstacle tracking trained and avoidance derived from babyhood's coefficients
  (``youth.npz``, Fig. 12(a));
- ``youth``: evaluated through pixels (Figs. 11, 12(b), 13) and on the bus (``youth.mcap``).

A stage whose outputs exist is skipped (``--force`` redoes it). Each stage's own output goes to
``logs/<stage>.log``; the terminal gets one line per stage. Numbers go to ``numbers.json``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from roboinfant.world_sim.body import Body


class StageError(RuntimeError):
    """A stage failed; the message names the stage (and the file, when one was bad)."""


@dataclass(frozen=True)
class Sizes:
    """How much each stage does (``--quick``: a few minutes in all)."""

    babble_frames: int = 4000
    pursuit_steps: int = 2_000_000
    avoid_steps: int = 1_000_000
    detour_episodes: int = 1500  # the learned detour's graded training rooms
    pixel_episodes: int = 8  # through pixels, each twice (the policy, random): ~20 s a pair
    bus_episodes: int = 4  # the first pixel episodes again, through the five processes
    youth_rooms: int = 4  # through pixels, each run four ways (youth, paper, pursuit, random)
    bus_rooms: int = 2
    geometric_rooms: int = 100  # the geometric world, with the planner beside it
    youth_frames: int = 900  # a youth episode's frames before it times out (the policy's)
    heldout_rooms: int = 12  # youth through pixels on rooms never tuned on (HELDOUT_SEED...)
    study_seeds: int = 1  # the LEM study: seeds per task size and method
    study_budget: int = 2_000_000


# youth's held-out rooms: seeds from here on were never looked at while the project was tuned
# (its development rooms are 100 + seed onwards); they are the README's youth headline
HELDOUT_SEED = 1000

FULL = Sizes()
QUICK = Sizes(babble_frames=900, pursuit_steps=300_000, avoid_steps=200_000, detour_episodes=30,
              pixel_episodes=2, bus_episodes=1, youth_rooms=1, bus_rooms=1, geometric_rooms=10,
              youth_frames=450, heldout_rooms=1,
              study_seeds=1,
              study_budget=300_000)


@dataclass
class Stage:
    """One stage: what it writes, what it reads (file: the stage that wrote it), its work."""

    name: str
    outputs: tuple[str, ...]
    inputs: dict[str, str]
    run: Callable[[Run], dict]
    expect_s: float  # this stage's share of a run, in seconds on this machine at full size:
    # the ETA scales them by the pace of the stages already run


@dataclass
class Run:
    """The run directory, its seed and sizes, and what the stages measured."""

    out: str
    seed: int
    sizes: Sizes
    listen: str
    numbers: dict = field(default_factory=dict)
    log: io.TextIOBase | None = None  # the running stage's log file
    body: Body | None = None  # --body: the robot world_sim renders and moves (None: today's)

    @property
    def truth(self) -> Body:
        """The body world_sim renders and moves (today's without ``--body``): what the learned
        values are printed beside, evaluation only."""
        return self.body or Body()

    def env(self, name: str) -> str:
        """The environment a stage's worlds run in: the preset ``name``, or with ``--body`` the
        preset on that body (a file of the run, ``envs/NAME.toml``)."""
        if self.body is None:
            return name
        from roboinfant.world_sim import envs
        path = self.path(os.path.join("envs", f"{name}.toml"))
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as fh:
            fh.write(envs.to_toml(dataclasses.replace(envs.load(name), body=self.body)))
        return path

    def path(self, name: str) -> str:
        """A file of the run."""
        return os.path.join(self.out, name)

    @property
    def quick(self) -> bool:
        """Run at the quick sizes."""
        return self.sizes == QUICK


def _say(run: Run) -> Callable[[str], None]:
    """A job's progress lines into the stage's log, as they come (tail it to watch)."""
    def say(text: str) -> None:
        run.log.write(text + "\n")
        run.log.flush()
    return say


def _did(run: Run, what: str, result: object) -> None:
    """A job's result into the stage's log."""
    run.log.write(f"{what}: {result}\n")
    run.log.flush()


# -- the stages ----------------------------------------------------------------------------------
def babyhood(run: Run) -> dict:
    """§3 on the bus: wander, record, fit."""
    from roboinfant.lab import bus_eval, offline
    from roboinfant.learner import babyhood as bh
    rec = run.path("babyhood.mcap")
    if os.path.exists(rec):
        os.replace(rec, rec + ".previous")
    bus_eval.wander(rec, run.sizes.babble_frames, run.seed, run.listen, run.log,
                    env=run.env("empty"))
    res = offline.fit_file(rec)
    if res.problem:
        raise StageError(f"babyhood.mcap: {res.problem}")
    bh.save(res.model, run.path("sensorimotor.npz"), res.centers, res.grid_shape, res.lag_gain)
    figures = offline.figures(res, run.path("figures"))
    _did(run, "babyhood fit", f"{res.pairs} settled flow fields paired; figures {figures}")
    return {"top2_energy": float(res.top2_energy), "r2_forward": float(res.r2_forward),
            "r2_turn": float(res.r2_turn), **learned_beside_truth(run, res.lag_gain)}


def learned_beside_truth(run: Run, lag_gain: float) -> dict:
    """What babyhood learned of the body (egomotion's fit of the model: the camera's tilt,
    focal length and offset ahead of the axle; ``lag_gain``, the wheels' lag per frame; the
    largest error of an action's step and turn in the trainers' self-model worlds, as a share)
    beside the body world_sim rendered (evaluation only: the robot is never told the truth)."""
    from roboinfant.lab import childhood, self_model
    from roboinfant.science import egomotion
    from roboinfant.world_sim import physics
    from roboinfant.world_sim.geometric import WorldBody
    from roboinfant.world_sim.settings import WorldSimConfig
    geometry = egomotion.from_model(run.path("sensorimotor.npz"))
    truth = run.truth
    step, turn = self_model.motion_error(  # the trainers' worlds beside the body's motion
        self_model.learned(geometry), WorldBody.truth(truth, childhood.wheel_table(), "run"))
    return {"learned_tilt_deg": float(np.degrees(geometry.tilt)),
            "true_tilt_deg": truth.camera_tilt_deg,
            "learned_focal_px": float(geometry.focal), "true_focal_px": truth.focal_px,
            # the camera's offset ahead of the axle, in camera heights (babyhood's unit)
            "learned_forward_h": float(geometry.forward),
            "true_forward_h": truth.camera_forward / truth.camera_height,
            "learned_lag_gain": float(lag_gain),
            "true_lag_gain": float(physics.lag_gain(truth.params(), 1 / WorldSimConfig().rate)),
            "self_model_step_error": step, "self_model_turn_error": turn}


def childhood(run: Run) -> dict:
    """§4: pursuit trained (LEM, against uniform starts), through pixels and on the bus."""
    from roboinfant.lab import childhood_runs as cr
    from roboinfant.learner.pursuit import PursuitConfig
    s, say = run.sizes, _say(run)
    cfg = PursuitConfig(total_steps=s.pursuit_steps, seed=run.seed)
    cfg.validate()
    model = run.path("sensorimotor.npz")  # it trains moving as babyhood learned it moves
    train = cr.train_pursuit(cfg, run.env("target"), run.path("pursuit.npz"),
                             run.path("figures/childhood_curves.png"), True, say, model=model)
    _did(run, "train pursuit", train)
    study_cfg = PursuitConfig(total_steps=s.study_budget, seed=run.seed)
    study = cr.study_lem(study_cfg, "target", list(range(run.seed, run.seed + s.study_seeds)),
                         run.path("figures/lem_study.png"), say, model=model)
    _did(run, "LEM study: hardest size's speed-up", study.speedup_hardest)
    seed = 100 + run.seed
    px = cr.evaluate_pursuit(run.path("pursuit.npz"), s.pixel_episodes, run.env("target"),
                             seed, "pixels")
    _did(run, "eval pursuit (pixels)", px)
    bus = cr.evaluate_pursuit(run.path("pursuit.npz"), s.bus_episodes, run.env("target"),
                              seed, "bus",
                              baseline=False, listen=run.listen, log=run.log,
                              record=run.path("childhood.mcap"))
    _did(run, "eval pursuit (bus)", bus)
    from roboinfant.world_sim import physics
    truth = run.truth
    return {"train_success": train.success,
            # the bumper's radius in camera heights, learned from contacts, beside the truth
            "learned_reach_h": train.reach, "reach_contacts": train.reach_contacts,
            "true_reach_h": physics.ROBOT_RADIUS / truth.camera_height,
            "lem_speedup": train.lem_speedup,
            "lem_speedup_hardest": study.speedup_hardest,
            "pixels_success": px.success,
            "random_success": px.random_success,
            "bus_success": bus.success,
            "bus_episodes": s.bus_episodes,
            "bus_equal_pixels": cr.share_equal(bus.episodes, px.episodes)}


def avoid(run: Run) -> dict:
    """§4.3(b): obstacle tracking learned like pursuit; avoidance from the four categories."""
    from roboinfant.lab import youth_runs as yr
    from roboinfant.learner import avoid as av
    say = _say(run)
    t_cfg = av.tracking_config(total_steps=run.sizes.avoid_steps, seed=run.seed)
    t_cfg.validate()
    train = yr.train_avoid(t_cfg, run.path("sensorimotor.npz"), run.path("pursuit.npz"),
                           run.path("youth.npz"), say=say, max_steps=run.sizes.youth_frames)
    _did(run, "train avoid", train)
    for f in (train.curve, train.categories):
        os.replace(f, run.path(os.path.join("figures", os.path.basename(f))))
    detour = yr.train_detour(run.path("youth.npz"), run.sizes.detour_episodes, None, run.seed,
                             say=say)
    _did(run, "train detour", detour)
    return {"tracking_success": train.tracking_success, "detour_top_grade": detour.top_grade}


def youth(run: Run) -> dict:
    """§5: coordination through pixels (with Figs. 11-13) and on the bus."""
    from roboinfant.lab import childhood_runs as cr
    from roboinfant.lab import youth_runs as yr
    s = run.sizes
    policy, model, seed = run.path("youth.npz"), run.path("sensorimotor.npz"), 100 + run.seed
    px = yr.evaluate_youth(policy, s.youth_rooms, run.env("youth"), seed, "pixels", model,
                           learned=False, figures=run.path("figures"))  # learned: geometric
    _did(run, "eval youth (pixels)", px.numbers())
    bus = yr.evaluate_youth(policy, s.bus_rooms, run.env("youth"), seed, "bus", model,
                            baseline=False,
                            listen=run.listen, log=run.log, record=run.path("youth.mcap"))
    _did(run, "eval youth (bus)", bus.numbers())
    geo = yr.evaluate_youth(policy, s.geometric_rooms, run.env("youth"), seed, "geometric", model,
                            planner=True)
    _did(run, "eval youth (geometric)", geo.numbers())
    # the held-out rooms with their yardsticks beside them: the paper's rule, pursuit alone and
    # random through pixels, and the room-knowing planner on the same rooms, geometric
    held = yr.evaluate_youth(policy, s.heldout_rooms, run.env("youth"), HELDOUT_SEED + run.seed,
                             "pixels", model, learned=False)
    _did(run, "eval youth (pixels, held-out rooms)", held.numbers())
    held_geo = yr.evaluate_youth(policy, s.heldout_rooms, run.env("youth"),
                                 HELDOUT_SEED + run.seed, "geometric", model, planner=True,
                                 learned=False)
    _did(run, "eval youth (geometric, held-out rooms)", held_geo.numbers())
    out = {k: v for k, v in px.numbers().items() if not k.startswith("learned_")}
    g = geo.numbers()  # the learned detour: the geometric rooms'
    out.update({f"geometric_{k}": g[k]
                for k in ("success", "collisions", "paper_success", "pursuit_only_success",
                          "learned_success", "learned_collisions")})
    out["planner_success"] = float(geo.planner.success.mean())
    h = held.numbers()
    out.update(heldout_success=h["success"], heldout_collisions=h["collisions"],
               heldout_rooms=s.heldout_rooms,
               **{f"heldout_{k}": h[k] for k in ("paper_success", "pursuit_only_success",
                                                 "pursuit_only_collisions", "random_success")},
               heldout_geometric_success=held_geo.numbers()["success"],
               heldout_planner_success=float(held_geo.planner.success.mean()))
    out.update({f"heldout_failed_{k}": float(v)  # how the held-out rooms that failed failed
                for k, v in yr.failures(held.outcomes["youth"]).items()})
    b = bus.numbers()
    out.update(bus_success=b["success"], bus_collisions=b["collisions"],
               bus_episodes=s.bus_rooms,
               bus_equal_pixels=cr.share_equal(bus.episodes, px.episodes))
    return out


def _check_npz(stage: str, path: str, loader: Callable[[str], object], producer: str) -> None:
    try:
        loader(path)
    except (ValueError, OSError) as exc:
        raise StageError(f"stage {stage}: {os.path.basename(path)} from stage {producer} is "
                         f"unusable ({exc}); rerun with --force") from None


def _inputs_ok(stage: Stage, run: Run) -> None:
    """Each input file is there and loads, or StageError naming it and its stage."""
    from roboinfant.learner import policy_file
    from roboinfant.learner import youth as yo
    from roboinfant.tracker.obstacles import check_model
    loaders = {
        "sensorimotor.npz": check_model,
        "pursuit.npz": policy_file.load_policy,
        "youth.npz": yo.load,
    }
    for f, producer in stage.inputs.items():
        path = run.path(f)
        if not os.path.isfile(path):
            raise StageError(f"stage {stage.name}: needs {f} from stage {producer}, which is "
                             "missing; rerun with --force")
        _check_npz(stage.name, path, loaders[f], producer)


STAGES = (
    Stage("babyhood", ("babyhood.mcap", "sensorimotor.npz"), {}, babyhood, 25),
    Stage("childhood", ("pursuit.npz", "childhood.mcap"), {"sensorimotor.npz": "babyhood"},
          childhood, 30),
    Stage("avoid", ("youth.npz",), {"sensorimotor.npz": "babyhood", "pursuit.npz": "childhood"},
          avoid, 170),
    Stage("youth", ("youth.mcap",), {"sensorimotor.npz": "babyhood", "youth.npz": "avoid"},
          youth, 230),
)


def bringup(out: str, seed: int, quick: bool, force: bool, listen: str,
            say: Callable[[str], None] = print, body: Body | None = None) -> Run:
    """Run (or skip) every stage in order, then write the report; StageError on a failure
    (what earlier stages wrote is kept). ``body``: every stage's worlds on that body (None:
    today's); a run directory made on another body is redone, not skipped."""
    from roboinfant.lab import report
    sizes = QUICK if quick else FULL
    run = Run(out, seed, sizes, listen, body=body)
    os.makedirs(run.path("logs"), exist_ok=True)
    os.makedirs(run.path("figures"), exist_ok=True)
    saved = run.path("numbers.json")
    if os.path.isfile(saved):
        try:
            with open(saved) as fh:
                kept = json.load(fh)
            run.numbers = kept.get("stages", {})
            if kept.get("body") != _body_row(body):  # made on another body: nothing is kept
                say(f"the run directory was made on another body ({kept.get('body')}): "
                    "every stage runs again")
                run.numbers = {}
        except (OSError, ValueError, AttributeError):
            run.numbers = {}
    scale = 0.25 if quick else 1.0
    left = sum(st.expect_s for st in STAGES) * scale
    spent = expected_done = 0.0  # this run's seconds in the stages run, and what they expected
    t_all = time.monotonic()
    timings: dict[str, float] = {}
    for i, st in enumerate(STAGES, 1):
        done = all(os.path.exists(run.path(f)) for f in st.outputs) and st.name in run.numbers
        head = f"[{i}/{len(STAGES)}] {st.name:<9}"
        if done and not force:
            say(f"{head} skipped (its outputs exist: {', '.join(st.outputs)})")
            left -= st.expect_s * scale
            continue
        _inputs_ok(st, run)
        eta = estimate(spent, expected_done, left)
        say(f"{head} running ..." + ("" if eta is None else
                                     f" (ETA {eta / 60:.1f} min for what is left)")
            + f"; log {run.path('logs/' + st.name + '.log')}")
        t0 = time.monotonic()
        with open(run.path(f"logs/{st.name}.log"), "w") as log:
            run.log = log
            try:  # a stray print goes to the log too; stderr keeps the jobs' progress bars
                with contextlib.redirect_stdout(log):
                    run.numbers[st.name] = st.run(run)
            except (StageError, ValueError, RuntimeError) as exc:
                raise StageError(f"stage {st.name}: {exc}") from None
        timings[st.name] = time.monotonic() - t0
        left -= st.expect_s * scale
        spent += timings[st.name]
        expected_done += st.expect_s * scale
        nums = ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                         for k, v in run.numbers[st.name].items())
        say(f"{head} done in {timings[st.name]:.0f} s: {nums}")
        _save(run, timings)
    _save(run, timings)
    path = report.write(run, timings, time.monotonic() - t_all)
    say(f"report: {path}")
    return run


def estimate(spent: float, expected_done: float, expected_left: float) -> float | None:
    """Seconds left: what is left of the stages' expected seconds, at the pace this run kept in
    the stages it has run (None before one has run: no pace yet to go by)."""
    if expected_done <= 0 or spent <= 0:
        return None
    return expected_left * spent / expected_done


def _save(run: Run, timings: dict[str, float]) -> None:
    with open(run.path("numbers.json"), "w") as fh:
        json.dump({"seed": run.seed, "quick": run.quick, "body": _body_row(run.body),
                   "stages": run.numbers, "seconds": timings}, fh, indent=1)


def _body_row(body: Body | None) -> dict | None:
    """The body as numbers.json keeps it (None: today's)."""
    return None if body is None else dataclasses.asdict(body)

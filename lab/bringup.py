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

import argparse
import contextlib
import io
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from roboinfant.cli.errors import CliError, at_least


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
    study_seeds: int = 1  # the LEM study: seeds per task size and method
    study_budget: int = 2_000_000


FULL = Sizes()
QUICK = Sizes(babble_frames=900, pursuit_steps=300_000, avoid_steps=200_000, detour_episodes=30,
              pixel_episodes=2, bus_episodes=1, youth_rooms=1, bus_rooms=1, geometric_rooms=10,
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

    def path(self, name: str) -> str:
        """A file of the run."""
        return os.path.join(self.out, name)


def _cli(argv: list[str], log: io.TextIOBase) -> str:
    """Run one roboinfant command in this process, its output into ``log`` as it comes (tail
    it to watch); its output text."""
    from roboinfant import cli
    log.write(f"$ roboinfant {' '.join(argv)}\n")
    log.flush()
    start = log.tell()
    with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        code = cli.main(argv)
    log.flush()
    with open(log.name) as fh:
        fh.seek(start)
        text = fh.read()
    log.write("\n")
    if code >= 128:  # Ctrl-C or SIGTERM: the whole bring-up stops here
        raise StageError(f"`roboinfant {' '.join(argv[:2])}` was interrupted (exit {code})")
    if code != 0:
        last = [line for line in text.splitlines() if line.strip()][-1:] or ["(no output)"]
        raise StageError(f"`roboinfant {argv[0]} {argv[1] if len(argv) > 1 else ''}` "
                         f"exited {code}: {last[0]}")
    return text


def _line(text: str, tag: str) -> dict[str, str]:
    """The key=value pairs of the last line starting with ``tag``."""
    lines = [ln for ln in text.splitlines() if ln.startswith(tag + " ")]
    if not lines:
        raise StageError(f"no {tag} line in the output")
    return dict(kv.split("=", 1) for kv in lines[-1].split()[1:] if "=" in kv)


# -- the stages ----------------------------------------------------------------------------------
def babyhood(run: Run) -> dict:
    """§3 on the bus: wander, record, fit."""
    log = run.log
    rec = run.path("babyhood.mcap")
    if os.path.exists(rec):
        os.replace(rec, rec + ".previous")
    _cli(["up", "babyhood", "--record", rec, "--frames", str(run.sizes.babble_frames),
          "--seed", str(run.seed), "--listen", run.listen, "--no-monitor"], log)
    text = _cli(["babyhood", "fit", rec, "-o", run.path("sensorimotor.npz"), "--figures",
                 run.path("figures")], log)
    vals = _line(text, "BABYHOOD")
    return {k: float(v) for k, v in vals.items()}


def childhood(run: Run) -> dict:
    """§4: pursuit trained (LEM, against uniform starts), through pixels and on the bus."""
    log, s = run.log, run.sizes
    text = _cli(["train", "pursuit", "-o", run.path("pursuit.npz"), "--total-steps",
                 str(s.pursuit_steps), "--seed", str(run.seed), "--compare-uniform",
                 "--figure", run.path("figures/childhood_curves.png")], log)
    train = _line(text, "TRAIN")
    study = _cli(["train", "pursuit", "--study", "lem", "--study-seeds", str(s.study_seeds),
                  "--total-steps", str(s.study_budget), "--seed", str(run.seed), "--figure",
                  run.path("figures/lem_study.png")], log)
    speedup = float(_line(study, "LEMSTUDY")["lem_speedup_hardest"])
    ev = ["eval", "pursuit", "--policy", run.path("pursuit.npz"), "--seed", str(100 + run.seed),
          "--list"]
    px_text = _cli(ev + ["--episodes", str(s.pixel_episodes), "--pixels"], log)
    px = _line(px_text, "EVAL")
    bus_text = _cli(ev + ["--episodes", str(s.bus_episodes), "--bus", "--no-baseline",
                          "--listen", run.listen, "--record", run.path("childhood.mcap")], log)
    return {"train_success": float(train["success"]),
            "lem_speedup": float(train.get("lem_speedup", "nan")),
            "lem_speedup_hardest": speedup,
            "pixels_success": float(px["success"]),
            "random_success": float(px["random_success"]),
            "bus_success": float(_line(bus_text, "EVAL")["success"]),
            "bus_episodes": s.bus_episodes,
            "bus_equal_pixels": _same_episodes(bus_text, px_text)}


def _same_episodes(bus_text: str, px_text: str) -> float:
    """The share of the bus run's episodes equal to the same pixel episodes (EPISODE lines:
    outcome and frames)."""
    bus = [ln for ln in bus_text.splitlines() if ln.startswith("EPISODE ")]
    px = [ln for ln in px_text.splitlines() if ln.startswith("EPISODE ")][:len(bus)]
    if not bus or len(px) < len(bus):
        raise StageError("no EPISODE lines to compare the bus with the pixels")
    return sum(a == b for a, b in zip(bus, px, strict=True)) / len(bus)


def avoid(run: Run) -> dict:
    """§4.3(b): obstacle tracking learned like pursuit; avoidance from the four categories."""
    text = _cli(["train", "avoid", "--model", run.path("sensorimotor.npz"), "--pursuit",
                 run.path("pursuit.npz"), "-o", run.path("youth.npz"), "--total-steps",
                 str(run.sizes.avoid_steps), "--seed", str(run.seed)], run.log)
    train = _line(text, "TRAIN")
    for f in ("youth_curve.png", "youth_fig12a_categories.png"):
        os.replace(run.path(f), run.path(os.path.join("figures", f)))
    detour = _line(_cli(["train", "detour", "-o", run.path("youth.npz"), "--detour-episodes",
                         str(run.sizes.detour_episodes), "--seed", str(run.seed)], run.log),
                   "TRAIN")
    return {"tracking_success": float(train["tracking_success"]),
            "detour_top_grade": int(detour["top_grade"])}


def youth(run: Run) -> dict:
    """§5: coordination through pixels (with Figs. 11-13) and on the bus."""
    s = run.sizes
    ev = ["eval", "youth", "--policy", run.path("youth.npz"), "--model",
          run.path("sensorimotor.npz"), "--seed", str(100 + run.seed), "--list"]
    text = _cli(ev + ["--pixels", "--episodes", str(s.youth_rooms), "--figures",
                      run.path("figures"), "--no-learned"], run.log)  # learned: geometric
    y = _line(text, "YOUTH")
    bus_text = _cli(ev + ["--bus", "--no-baseline", "--episodes", str(s.bus_rooms), "--listen",
                          run.listen, "--record", run.path("youth.mcap")], run.log)
    bus = _line(bus_text, "YOUTH")
    out = {k: float(v) for k, v in y.items()  # the learned detour: the geometric rooms'
           if k not in ("episodes", "world") and not k.startswith("learned_")}
    geo_text = _cli(ev[:-1] + ["--episodes", str(s.geometric_rooms), "--planner"], run.log)
    geo = _line(geo_text, "YOUTH")
    out.update({f"geometric_{k}": float(v) for k, v in geo.items()
                if k in ("success", "collisions", "paper_success", "pursuit_only_success",
                         "learned_success", "learned_collisions")})
    out["planner_success"] = float(_line(geo_text, "YOUTH_PLANNER")["success"])
    out.update(bus_success=float(bus["success"]), bus_collisions=float(bus["collisions"]),
               bus_episodes=s.bus_rooms, bus_equal_pixels=_same_episodes(bus_text, text))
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
    Stage("childhood", ("pursuit.npz", "childhood.mcap"), {}, childhood, 30),
    Stage("avoid", ("youth.npz",), {"sensorimotor.npz": "babyhood", "pursuit.npz": "childhood"},
          avoid, 170),
    Stage("youth", ("youth.mcap",), {"sensorimotor.npz": "babyhood", "youth.npz": "avoid"},
          youth, 230),
)


def bringup(out: str, seed: int, quick: bool, force: bool, listen: str,
            say: Callable[[str], None] = print) -> Run:
    """Run (or skip) every stage in order, then write the report; StageError on a failure
    (what earlier stages wrote is kept)."""
    from roboinfant.lab import report
    sizes = QUICK if quick else FULL
    run = Run(out, seed, sizes, listen)
    os.makedirs(run.path("logs"), exist_ok=True)
    os.makedirs(run.path("figures"), exist_ok=True)
    saved = run.path("numbers.json")
    if os.path.isfile(saved):
        try:
            with open(saved) as fh:
                run.numbers = json.load(fh).get("stages", {})
        except (OSError, ValueError):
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
            try:
                run.numbers[st.name] = st.run(run)
            except StageError as exc:
                raise StageError(f"stage {st.name}: {exc}") from None
            except CliError as exc:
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
        json.dump({"seed": run.seed, "quick": run.sizes == QUICK, "stages": run.numbers,
                   "seconds": timings}, fh, indent=1)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of `roboinfant bringup`."""
    p.add_argument("-o", "--out", default="runs/bringup", help="run directory")
    p.add_argument("--seed", type=at_least(0), default=0)
    p.add_argument("--quick", action="store_true", help="short stages (a few minutes)")
    p.add_argument("--force", action="store_true", help="redo stages whose outputs exist")
    p.add_argument("-l", "--listen", default="tcp/127.0.0.1:7447",
                   help="endpoint of the embedded router of the bus stages")


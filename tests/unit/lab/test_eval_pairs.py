"""Every pair of `eval youth`'s flags (off the bus) either works together or is refused in one
line: no traceback, nothing half done."""

import dataclasses
import itertools

import pytest

from roboinfant import cli
from roboinfant.learner import youth


@pytest.fixture(scope="module")
def short_policy(youth_policy_file, tmp_path_factory):
    """The youth policy with 150-frame episodes: the pairs are about flags, not the room."""
    pol = youth.load(youth_policy_file)
    pol.cfg = dataclasses.replace(pol.cfg, max_steps=150)
    path = str(tmp_path_factory.mktemp("pairs") / "youth-short.npz")
    youth.save(path, pol)
    return path

FLAGS = {
    "pixels": ["--pixels"],
    "no-baseline": ["--no-baseline"],
    "figures": ["--figures", "{tmp}/figs"],
    "reference": ["--reference"],
    "planner": ["--planner"],
    "no-learned": ["--no-learned"],
    "list": ["--list"],
    "switch-px": ["--switch-px", "40"],
    "model": ["--model", "{model}"],
}
REFUSED = {("pixels", "planner"): "--planner"}  # the planner reads the geometric world's truth


@pytest.mark.parametrize("a,b", list(itertools.combinations(FLAGS, 2)))
def test_a_pair_of_eval_youth_flags_works_or_is_refused_in_one_line(
        a, b, short_policy, sensorimotor_file, tmp_path, capsys):
    fill = {"tmp": str(tmp_path), "model": sensorimotor_file}
    argv = ["eval", "youth", "--policy", short_policy, "--episodes", "1", "--seed", "3"]
    for f in (a, b):
        argv += [x.format(**fill) for x in FLAGS[f]]
    if "pixels" in (a, b) and "model" not in (a, b):
        argv += ["--model", sensorimotor_file]
    code = cli.main(argv)
    out, err = capsys.readouterr()
    refused = REFUSED.get((a, b))
    if "model" in (a, b) and not {"pixels", "figures"} & {a, b}:
        refused = "--model: eval youth reads it through pixels"  # else it would be ignored
    if refused:
        assert code == 1 and len(err.strip().splitlines()) == 1 and refused in err, err
        return
    assert code == 0, err
    youth = [ln for ln in out.splitlines() if ln.startswith("YOUTH ")]
    assert len(youth) == 1 and "episodes=1" in youth[0]
    assert ("world=pixels" in youth[0]) == ("pixels" in (a, b))
    if "figures" in (a, b):
        assert (tmp_path / "figs" / "fig13_coordinated.png").stat().st_size > 1000
    if "list" in (a, b):
        assert sum(ln.startswith("EPISODE 0 ") for ln in out.splitlines()) == 1
    if "no-baseline" in (a, b):
        assert "pursuit_only_success=nan" in youth[0]
    if "planner" in (a, b):
        assert sum(ln.startswith("YOUTH_PLANNER ") for ln in out.splitlines()) == 1
    if "reference" in (a, b):
        assert sum(ln.startswith("YOUTH_REFERENCE ") for ln in out.splitlines()) == 1


UNREAD = {  # a flag of one task given to another: refused, never ignored
    "pursuit": [["--figures", "x"], ["--reference"], ["--planner"], ["--no-learned"],
                ["--switch-px", "40"], ["--model", "m.npz"]],
    "detection": [["--policy", "p.npz"], ["--pixels"], ["--bus"], ["--local"], ["--list"],
                  ["--no-baseline"], ["--figures", "x"], ["--reference"], ["--planner"],
                  ["--switch-px", "40"], ["--record", "r.mcap"]],
}


@pytest.mark.parametrize("task,flag", [(t, f) for t, fs in UNREAD.items() for f in fs])
def test_a_flag_the_task_does_not_read_is_refused_in_one_line(task, flag, capsys):
    base = ["eval", task] + (["--policy", "p.npz"] if task == "pursuit" else
                             ["--model", "m.npz"])
    assert cli.main(base + flag) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{flag[0]}: a flag of `eval " in err, err
    assert f"not of `eval {task}`" in err


@pytest.mark.parametrize("flags,says", [
    (["--bus-log", "b.log"], "--bus-log: only with --bus or --local"),
    (["--pixels", "--bus-log", "b.log"], "--bus-log: only with --bus or --local"),
    (["--record", "r.mcap"], "--record: only with --bus or --local"),
    (["--listen", "tcp/127.0.0.1:7000"], "--listen: only with --bus"),
    (["--local", "--listen", "tcp/127.0.0.1:7000"], "--listen: only with --bus")])
def test_a_bus_flag_off_the_bus_is_refused_in_one_line(flags, says, capsys):
    for task in ("pursuit", "youth"):
        assert cli.main(["eval", task, "--policy", "p.npz", *flags]) == 1
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and says in err, err

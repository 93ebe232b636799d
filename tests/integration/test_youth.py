"""Youth through the command line and on the bus: its eval line and errors, the learned detour's
training, and restarts under `up youth`. The coordination itself (obstacle detection in the
tracker, avoidance subsuming pursuit in the arbiter, the learner counting world_sim's events) runs
on the local bus, tests/unit/lab/test_youth_local.py; its episodes through the five processes
equal to the pixels' in test_youth_eval.py."""

import shutil
import subprocess
import sys

import numpy as np

from tests.integration.harness import Up

CLI = [sys.executable, "-m", "roboinfant.cli"]


def test_eval_youth_line_and_errors(youth_policy_file, sensorimotor_file, tmp_path):
    r = subprocess.run(CLI + ["eval", "youth", "--policy", youth_policy_file, "--episodes", "20",
                              "--figures", str(tmp_path), "--reference"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    last, ref = r.stdout.strip().splitlines()[-2:]
    assert last.startswith("YOUTH ") and ref.startswith("YOUTH_REFERENCE ")
    ref_vals = dict(kv.split("=") for kv in ref.split()[1:])
    vals = dict(kv.split("=") for kv in last.split()[1:])
    # the hand-made turn-away reaches the ball but mostly after touching the blocker
    assert float(ref_vals["success"]) <= float(ref_vals["contacts"])
    assert float(vals["success"]) > float(ref_vals["success"]) + 0.2
    assert vals["world"] == "geometric" and vals["episodes"] == "20"
    assert float(vals["pursuit_only_collisions"]) >= 0.5  # the rooms block the straight path
    assert float(vals["random_success"]) < 0.2
    # counted as a user counts: a success is a contact in an episode with no collision, and the
    # coordinated robot beats both the paper's rule and pursuit alone in the same rooms
    assert float(vals["success"]) <= float(vals["contacts"])
    assert float(vals["success"]) >= 0.6 and float(vals["collisions"]) <= 0.15
    assert float(vals["success"]) > float(vals["paper_success"]) + 0.2
    assert float(vals["success"]) > float(vals["pursuit_only_success"]) + 0.3
    assert float(vals["random_excursion_m"]) >= 0
    assert (tmp_path / "fig13_coordinated.png").stat().st_size > 1000
    bad = subprocess.run(CLI + ["eval", "youth", "--policy", youth_policy_file, "--pixels",
                                "--model", str(tmp_path / "none.npz")], capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 1 and "none.npz: no such file" in bad.stderr
    bad = subprocess.run(CLI + ["up", "youth", "--policy", youth_policy_file, "--model",
                                str(tmp_path / "none.npz")], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 1 and "no such file" in bad.stderr


def test_train_detour_learns_into_the_policy_file_and_eval_runs_it_beside(youth_policy_file,
                                                                          tmp_path):
    from roboinfant.learner import youth
    pol = str(tmp_path / "youth.npz")
    shutil.copy(youth_policy_file, pol)
    r = subprocess.run(CLI + ["train", "detour", "-o", pol, "--detour-episodes", "60", "--envs",
                              "30", "--seed", "1"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("  grade ") == 2 and "TRAIN task=detour episodes=60" in r.stdout
    learned = youth.load(pol)
    assert learned.detour_q is not None and np.count_nonzero(learned.detour_q) > 20
    assert (learned.q_pursuit == youth.load(youth_policy_file).q_pursuit).all()  # kept as it was
    ev = subprocess.run(CLI + ["eval", "youth", "--policy", pol, "--episodes", "4"],
                        capture_output=True, text=True, timeout=300)
    assert ev.returncode == 0, ev.stderr
    vals = dict(kv.split("=") for kv in ev.stdout.strip().splitlines()[-1].split()[1:])
    assert 0 <= float(vals["learned_success"]) <= 1 and "  learned: success=" in ev.stdout
    off = subprocess.run(CLI + ["eval", "youth", "--policy", pol, "--episodes", "1",
                                "--no-learned", "--no-baseline"], capture_output=True, text=True,
                         timeout=300)
    assert "learned_success=nan" in off.stdout and "  learned:" not in off.stdout
    plain = subprocess.run(CLI + ["eval", "youth", "--policy", youth_policy_file, "--episodes",
                                  "1", "--no-baseline"], capture_output=True, text=True,
                           timeout=300)
    assert "learned_success=nan" in plain.stdout  # a policy without one: not run, not zero
    for args, says in ((["-o", str(tmp_path / "none.npz")], "none.npz: no such youth policy"),
                       (["-o", pol, "--env", "obstacles"], "--env obstacles: the parents grade"),
                       (["-o", pol, "--total-steps", "5"], "train detour takes")):
        bad = subprocess.run(CLI + ["train", "detour", *args], capture_output=True, text=True,
                             timeout=60)
        assert bad.returncode == 1 and says in bad.stderr and "Traceback" not in bad.stderr


def test_restarts_keep_their_flags_and_youth_goes_on(youth_policy_file, sensorimotor_file):
    """kill -9 of each service under `up youth --policy --model` (with a --learner-args flag):
    the launcher starts it again with exactly the command line it first had, and the learner,
    back with its policy, proposes moves again. A tracker restarted within an episode never
    heard the operator point at the ball: it reports the target unseen until the next room."""
    from tests.integration.harness import cmdline, kill_each_and_see_it_back

    with Up("youth", "--policy", youth_policy_file, "--model", sensorimotor_file,
            "--duration", "600", "--learner-args", "--epsilon 0.05") as up:
        assert b"--epsilon" in cmdline(up.pids()["learner"][-1])
        kill_each_and_see_it_back(up, ("learner", "tracker", "arbiter", "motor", "world_sim"))
        assert up.stop() == 0

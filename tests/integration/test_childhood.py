"""Childhood through the real commands: train, eval, the bus equal to the pixels, the parents'
curriculum, the realtime clock and restarts. Pursuit's decisions and rewards on its graph run
on the local bus (tests/unit/lab/test_pursuit_local.py)."""

import subprocess
import sys

import pytest

from tests.integration.harness import Collector, Up

CLI = [sys.executable, "-m", "roboinfant.cli"]


@pytest.fixture(scope="module")
def policy(tmp_path_factory, sensorimotor_file):
    """Pursuit trained as the bring-up trains it: moving as babyhood's model says the robot
    moves (the evaluations below run on the true body)."""
    path = str(tmp_path_factory.mktemp("pol") / "pursuit.npz")
    r = subprocess.run(CLI + ["train", "pursuit", "-o", path, "--model", sensorimotor_file],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("TRAIN steps=")
    vals = dict(kv.split("=") for kv in last.split()[1:])
    assert float(vals["success"]) >= 0.9
    # it learned the bumper's reach through the camera, and the file holds what it printed
    from roboinfant.learner.policy_file import load_reach
    assert int(vals["reach_contacts"]) >= 3
    assert abs(float(vals["reach_h"]) - 0.84) <= 0.1 * 0.84  # today's 0.21 m over 0.25 m
    assert round(load_reach(path), 3) == float(vals["reach_h"])
    return path


def test_eval_line(policy):
    r = subprocess.run(CLI + ["eval", "pursuit", "--policy", policy, "--episodes", "50"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    vals = dict(kv.split("=") for kv in r.stdout.strip().splitlines()[-1].split()[1:])
    assert vals["world"] == "geometric" and vals["episodes"] == "50"
    assert float(vals["success"]) >= 0.9 > float(vals["random_success"])
    bad = subprocess.run(CLI + ["eval", "pursuit", "--policy", "/nonexistent.npz"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "no such policy file" in bad.stderr


@pytest.mark.timeout(900)
def test_eval_bus_equals_pixels_episode_by_episode(policy):
    """Lockstep is deterministic: the five processes give the in-process pixel pipeline's
    outcomes and frame counts, episode by episode, on 5 seeded starts (some ending in contact),
    and so does the graph's services' own code in one process (--local); a frame world_sim
    stepped without its command would show as held= and fail it."""
    from tests.integration.harness import free_endpoint, run_together
    ev = CLI + ["eval", "pursuit", "--policy", policy, "--episodes", "5", "--list",
                "--no-baseline"]
    done = run_together({"pixels": ev + ["--pixels"],
                         "bus": ev + ["--bus", "--listen", free_endpoint()],
                         "local": ev + ["--local"]}, timeout=300)
    runs = {}
    for world, r in done.items():
        assert r.returncode == 0, r.stderr
        runs[world] = [ln for ln in r.stdout.splitlines() if ln.startswith("EPISODE ")]
        assert r.stdout.strip().splitlines()[-1].endswith(f"world={world}")
    assert len(runs["pixels"]) == 5 and any("success=1" in ln for ln in runs["pixels"])
    assert runs["bus"] == runs["pixels"] == runs["local"]
    bad = subprocess.run(CLI + ["eval", "pursuit", "--policy", policy, "--bus", "--local"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "choose one" in bad.stderr


def test_the_parents_run_the_curriculum_on_their_own(policy):
    """`up childhood-lem`: world_sim's parents end each episode and choose the next start; the
    learner follows and asks for no reset (a requested reset's event names only the env)."""
    with Up("childhood-lem", "--policy", policy, "--duration", "600") as up:
        col = Collector(up.session(), ["sim/event", "tracker/target"])
        col.wait(lambda m: sum(e.kind == "contact" for e in m["sim/event"]) >= 4, timeout=150)
        events = col.snapshot("sim/event")
        col.close()
        assert up.stop() == 0
    resets = [e for e in events if e.kind == "reset"]  # (the first episode needs none)
    assert len(resets) >= 3
    assert all(e.detail.startswith("target; parents lem level ") for e in resets)
    ended = [e.detail for e in events if e.kind == "episode_end"]
    assert set(ended) <= {"contact", "timeout"} and ended.count("contact") >= 3
    ends = [line for line in up.lines if "learner: episode" in line]
    assert sum("contact" in line for line in ends) >= 3  # the learner counted the world's ends


def test_pursuit_on_the_realtime_clock(policy):
    """Realtime: world_sim waits for the services before frame 0 too, so the tracker hears the
    operator point at the target (it used to start at once, and the pursuit never began)."""
    with Up("childhood", "--policy", policy, "--clock", "realtime", "--duration", "600") as up:
        col = Collector(up.session(), ["sim/event", "tracker/target"])
        col.wait(lambda m: sum(e.kind == "contact" for e in m["sim/event"]) >= 2, timeout=150)
        targets = col.snapshot("tracker/target")
        col.close()
        assert up.stop() == 0
    assert sum(t.found for t in targets) > 0.5 * len(targets)


def test_restarts_keep_their_flags_and_pursuit_goes_on(policy):
    """kill -9 of pursuit's learner under `up childhood --policy` (with a --learner-args flag):
    it comes back with exactly the command line it first had, and proposes moves again (every
    other service's restart under a policy is test_youth.py's)."""
    from tests.integration.harness import kill_each_and_see_it_back

    with Up("childhood", "--policy", policy, "--duration", "600", "--learner-args",
            "--epsilon 0.05") as up:
        kill_each_and_see_it_back(up, ("learner",))
        assert up.stop() == 0

"""The local bus: a lockstep graph's services' own code in one process. Each frame gets one
wheel command, its own; two runs are the same run; a bad message is counted and dropped, not
fatal; a question no one answers is one line; what cannot run here is refused by name."""

import io

import pytest

from roboinfant.lab.local_bus import LocalBus
from roboinfant.messages import msgs
from roboinfant.tools import graph


def _babyhood(frames: int, seed: int = 3, log: io.StringIO | None = None, inject=None):
    """(wheel commands, world_sim's node) of ``frames`` frames of babyhood, in one process."""
    wheels: list[msgs.WheelCommand] = []
    ended: list[msgs.SimEvent] = []
    with LocalBus(graph.load_graph("babyhood"), seed=seed,
                  extra={"world_sim": ["--max-frames", str(frames)]}, log=log) as local:
        local.watch("motor/wheels", wheels.append)
        local.watch("sim/event", lambda e: ended.append(e) if e.kind == "episode_end" else None)
        if inject:
            inject(local)
        local.run(lambda: bool(ended), timeout=120)
        sim = local.nodes[0]
        return wheels, sim


def test_each_frame_gets_its_own_command_and_a_run_repeats_itself():
    wheels, sim = _babyhood(150)
    assert [w.frame_seq for w in wheels] == list(range(150))
    assert {w.reason for w in wheels} == {"action"}
    assert sim.service == "world_sim" and sim.published["camera/frame"] == 150
    again, _ = _babyhood(150)
    assert [(w.frame_seq, w.action) for w in again] == [(w.frame_seq, w.action) for w in wheels]
    other, _ = _babyhood(150, seed=4)
    assert [w.action for w in other] != [w.action for w in wheels]  # the seed is given


def test_a_malformed_message_is_counted_and_the_run_goes_on():
    log = io.StringIO()
    wheels, sim = _babyhood(
        60, log=log, inject=lambda local: local.queue.append(("msg", "motor/wheels", b"junk")))
    assert [w.frame_seq for w in wheels] == list(range(60))
    assert sim.rejected["motor/wheels"] == 1
    assert "rejected message on motor/wheels" in log.getvalue()


def test_a_question_no_one_answers_is_one_line():
    log = io.StringIO()
    with LocalBus(graph.load_graph("babyhood"), log=log) as local:
        tracker = local.nodes[1]
        req = msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1, env="", seed=-1, pose=[], target=[],
                                start=[], parents="")
        local.queries.clear()
        tracker.asker()("sim/reset", req)
        local.pump()
    assert log.getvalue().count("sim/reset: no service answers it") == 1


def test_what_cannot_run_in_one_process_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="realtime clock"):
        LocalBus(graph.load_graph("camera"))
    g = tmp_path / "rec.toml"
    g.write_text('clock = "lockstep"\n[services.world_sim]\n[services.camera]\n')
    with pytest.raises(ValueError, match="camera does not run in one process"):
        LocalBus(graph.load_graph(str(g)))
    with pytest.raises(ValueError, match=r"learner: .*--hold.*\(--seed"):
        LocalBus(graph.load_graph("babyhood"), extra={"learner": ["--hold", "many"]})

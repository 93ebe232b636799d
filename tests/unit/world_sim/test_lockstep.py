"""Lockstep's waiting rules: world_sim waits for a live, slow service and holds for a gone or
restarted one; each frame says which action moved the world into it, and the tracker's
detection uses it at once."""


import numpy as np
import pytest

from roboinfant.messages import msgs
from roboinfant.runtime.step import run_step
from roboinfant.runtime.testing import FakeNode
from roboinfant.tracker import node as tracker_node
from roboinfant.tracker.core import TrackerConfig
from roboinfant.world_sim.settings import WorldSimConfig
from roboinfant.world_sim.step import SimOnBus, SimStep


class Watch:
    """A liveliness watcher the test sets: who is gone, and who came back."""

    def __init__(self) -> None:
        self.gone_now: set[str] = set()
        self.returns: dict[str, list] = {}

    def missing(self, services) -> set[str]:
        return set(self.gone_now)

    def gone(self, services) -> set[str]:
        return set(self.gone_now) & set(services)

    def on_return(self, service, fn) -> None:
        self.returns.setdefault(service, []).append(fn)


def _sim(cfg: WorldSimConfig, monkeypatch):
    """world_sim's step on the one runner, on a fake node, liveliness watch and clock; frame 0
    out. The clock is a list whose first item the test moves on."""
    now = [1000.0]
    node, watch = FakeNode("world_sim"), Watch()
    node.watch_liveliness = lambda: watch  # type: ignore[method-assign]
    tick = run_step(node, SimOnBus(SimStep(cfg)), clock=lambda: now[0])
    assert tick is not None
    tick()  # everything alive: frame 0 goes out
    return node, watch, tick, now


def _frames(node) -> list[int]:
    return [f.frame_seq for f in node.sent["camera/frame"]]


def _held(node) -> list[msgs.SimEvent]:
    return [e for e in node.sent["sim/event"] if e.kind == "held"]


def test_a_live_slow_service_is_waited_for_until_the_patience_runs_out(monkeypatch):
    node, _, tick, now = _sim(WorldSimConfig(lockstep_timeout=0.5, lockstep_patience=10.0),
                              monkeypatch)
    for _ in range(30):  # 3 s of ticks
        now[0] += 0.1
        tick()
    assert _frames(node) == [0] and not _held(node)  # every service alive: wait
    cmd = msgs.WheelCommand(t=0, seq=0, frame_seq=0, action=0, omega_r=4.0, omega_l=4.0,
                            reason="action")
    node.feed("motor/wheels", cmd)  # the slow command, 3 s late, still counts
    assert _frames(node) == [0, 1] and not _held(node)
    now[0] += 11.0
    tick()
    assert _frames(node) == [0, 1, 2]
    (ev,) = _held(node)
    assert ev.frame_seq == 1 and "every service alive" in ev.detail


def test_a_gone_or_restarted_service_is_not_waited_for(monkeypatch):
    node, watch, tick, now = _sim(WorldSimConfig(lockstep_timeout=0.5, lockstep_patience=10.0),
                                  monkeypatch)
    watch.gone_now = {"learner"}
    now[0] += 0.3
    tick()
    assert _frames(node) == [0]  # not late yet
    now[0] += 0.3
    tick()
    assert _frames(node) == [0, 1]
    assert [(e.frame_seq, e.detail) for e in _held(node)] == [(0, "learner not alive")]
    watch.gone_now = set()
    for fn in watch.returns["learner"]:  # back, after frame 1 went out: it never saw it
        fn()
    now[0] += 0.6
    tick()
    assert _frames(node) == [0, 1, 2]
    assert _held(node)[-1].detail == "learner restarted since the frame went out"
    now[0] += 3.0  # frame 2 went out after the restart: wait for its command again
    tick()
    assert _frames(node) == [0, 1, 2]


def test_patience_below_the_timeout_is_refused():
    with pytest.raises(ValueError, match="lockstep-patience"):
        WorldSimConfig(lockstep_timeout=2.0, lockstep_patience=1.0).validate()


@pytest.mark.parametrize("clock", ["lockstep", "realtime"])
def test_each_frame_carries_the_action_that_moved_the_world_into_it(monkeypatch, clock):
    """A frame's causes travel with it: the action stepped into it (a watchdog stop is the
    stop action; an episode's first frame has none) and whether lockstep held the last one."""
    from roboinfant.science.actions import STOP_ACTION
    node, watch, tick, now = _sim(WorldSimConfig(env="target", clock=clock, lockstep_timeout=0.5),
                                  monkeypatch)

    def wheels(k: int, action: int) -> None:
        node.feed("motor/wheels", msgs.WheelCommand(
            t=0, seq=k, frame_seq=k, action=action, omega_r=4.0 if action >= 0 else 0.0,
            omega_l=4.0 if action >= 0 else 0.0,
            reason="action" if action >= 0 else "watchdog"))
        if clock == "realtime":
            now[0] += 1.0  # the next step is due
            tick()

    wheels(0, 7)
    wheels(1, -1)
    if clock == "lockstep":
        watch.gone_now = {"learner"}
        now[0] += 1.0
        tick()  # no command for frame 2: held
    frames = node.sent["camera/frame"]
    assert [f.action for f in frames[:3]] == [-1, 7, STOP_ACTION]
    assert frames[0].pointed and not any(f.pointed for f in frames[1:])
    assert not any(f.held for f in frames[:3])
    if clock == "lockstep":
        assert frames[3].held and frames[3].action == STOP_ACTION


def test_a_detection_goes_out_with_its_frame_given_the_frames_action(sensorimotor_file,
                                                                     monkeypatch):
    """No waiting for the command on another stream: each frame's candidates go out as it is
    handled, computed for the action the frame says moved the robot (none at an episode's
    first frame, or where the flow is not valid)."""
    from roboinfant.tracker.obstacles import ObstacleDetector
    from roboinfant.world_sim import envs
    from roboinfant.world_sim.core import World

    w = World(envs.load("obstacles-fixed"), seed=0)
    images = []
    for _ in range(4):
        images.append(w.render())
        w.step(4.0, 4.0)
    given: list = []
    update = ObstacleDetector.update
    monkeypatch.setattr(ObstacleDetector, "update",
                        lambda self, image, v, valid, action, box: (given.append(action),
                                                                    update(self, image, v, valid,
                                                                           action, box))[1])
    node = FakeNode("tracker")
    assert tracker_node.setup(node, TrackerConfig(model=sensorimotor_file)) is None
    assert node.subscriptions == {"camera/frame"}
    for k, action in enumerate((-1, 24, 24, 12)):
        node.feed("camera/frame", msgs.Frame(t=k / 30, seq=k, frame_seq=k, episode=0,
                                             image=images[k], action=action, held=k == 3))
        assert [c.frame_seq for c in node.sent["tracker/obstacles"]] == list(range(k + 1))
    assert given[0] is None and given[1:] == [24, 24, 12]
    assert np.all(np.isfinite(node.sent["tracker/obstacles"][-1].boxes))


def test_frame_0_waits_for_the_awaited_services_then_starts_without_them(caplog):
    """On the one runner: while a watched service has never been alive, no frame; once it is,
    frame 0; and after START_PATIENCE s without it, frame 0 with one line naming it."""
    from roboinfant.world_sim.step import START_PATIENCE
    for comes in (True, False):
        now = [50.0]
        node, watch = FakeNode("world_sim"), Watch()
        watch.gone_now = {"tracker"}
        node.watch_liveliness = lambda watch=watch: watch  # type: ignore[method-assign]
        tick = run_step(node, SimOnBus(SimStep(WorldSimConfig(wait_for=("tracker",)))),
                        clock=lambda now=now: now[0])
        for _ in range(5):
            now[0] += 1.0
            tick()
        assert _frames(node) == []
        if comes:
            watch.gone_now = set()
            tick()
            assert _frames(node) == [0]
        else:
            now[0] += START_PATIENCE
            tick()
            assert _frames(node) == [0]
            assert any("starting without tracker" in r.getMessage() for r in caplog.records)
    assert node.queries.keys() == {"sim/reset"}  # the step's answers, declared by the runner

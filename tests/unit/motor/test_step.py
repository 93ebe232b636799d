"""The motor's step: each action's wheel command, and the realtime watchdog as its tick, at
given times (no bus, no clock)."""

from roboinfant.messages import msgs
from roboinfant.motor.core import MotorConfig, wheel_velocities
from roboinfant.motor.step import MotorStep
from roboinfant.runtime.step import TickingStep, run_step
from roboinfant.runtime.testing import FakeNode


def action(k: int, a: int = 3) -> dict:
    return {"arbiter/action": msgs.Action(t=k / 30, seq=k, frame_seq=k, action=a,
                                          source="babble")}


def test_each_action_becomes_its_wheel_command():
    step = MotorStep(MotorConfig())
    step(action(7, 3), now=1.0)
    ((stream, cmd),) = step.out.take().messages
    assert stream == "motor/wheels" and cmd.frame_seq == 7 and cmd.reason == "action"
    assert (cmd.omega_r, cmd.omega_l) == wheel_velocities(MotorConfig(), 3)


def test_the_watchdog_stops_the_wheels_once_after_its_seconds_in_realtime_only():
    cfg = MotorConfig(clock="realtime", watchdog=0.25)
    step = MotorStep(cfg)
    step.tick(now=100.0)  # no action yet: the wheels are stopped already
    assert not step.out.take().messages
    step(action(1), now=10.0)
    step.out.take()
    step.tick(now=10.2)
    assert not step.out.take().messages  # 0.2 s: not yet
    step.tick(now=10.3)
    box = step.out.take()
    ((_, stop),) = box.messages
    assert (stop.reason, stop.omega_r, stop.omega_l, stop.action) == ("watchdog", 0, 0, -1)
    assert any("watchdog" in n.text for n in box.notes)
    step.tick(now=11.0)
    assert not step.out.take().messages  # once
    lock = MotorStep(MotorConfig(clock="lockstep", watchdog=0.25))
    lock(action(1), now=10.0)
    lock.out.take()
    lock.tick(now=20.0)
    assert not lock.out.take().messages  # lockstep: the world waits for each command


def test_run_step_puts_a_step_on_a_node_and_gives_back_its_tick():
    node = FakeNode("motor")
    times = iter([5.0, 5.1, 6.0])
    tick = run_step(node, MotorStep(MotorConfig(clock="realtime")), clock=lambda: next(times))
    assert isinstance(MotorStep(MotorConfig()), TickingStep) and tick is not None
    assert node.subscriptions == {"arbiter/action"}
    node.feed("arbiter/action", action(4)["arbiter/action"])  # at 5.0
    tick()  # 5.1: within the watchdog
    assert [w.reason for w in node.sent["motor/wheels"]] == ["action"]
    tick()  # 6.0: past it
    assert [w.reason for w in node.sent["motor/wheels"]] == ["action", "watchdog"]

"""The motor as a step: each action to its wheel velocities (eq. (1)'s inputs), and in realtime
the watchdog as the step's tick (the wheels stop when actions stop coming)."""

from __future__ import annotations

from roboinfant.messages import msgs
from roboinfant.motor.core import MotorConfig, watchdog_expired, wheel_velocities
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.step import Inputs, part

INPUTS = ("arbiter/action",)
OUTPUTS = ("motor/wheels",)


class MotorStep:
    """arbiter/action in, motor/wheels out; ``tick`` stops the wheels after ``cfg.watchdog`` s
    without an action (realtime only: in lockstep the world waits for each command)."""

    inputs, outputs = INPUTS, OUTPUTS

    def __init__(self, cfg: MotorConfig) -> None:
        self.cfg, self.out = cfg, Outbox()
        self.last: float | None = None  # when the last action came
        self.stopped = True
        self.t = 0.0  # the last action's sim time

    def __call__(self, inputs: Inputs, now: float) -> None:
        """One action's wheel command."""
        a = part(inputs, "arbiter/action", msgs.Action)
        wr, wl = wheel_velocities(self.cfg, a.action)
        self.out.put("motor/wheels", msgs.WheelCommand(
            t=a.t, seq=0, frame_seq=a.frame_seq, action=a.action, omega_r=wr, omega_l=wl,
            reason="action"))
        self.last, self.stopped, self.t = now, False, a.t

    def tick(self, now: float) -> None:
        """The realtime watchdog: one stop command once actions have stopped coming."""
        if self.cfg.clock != "realtime" or self.stopped:
            return
        if watchdog_expired(self.last, now, self.cfg.watchdog):
            self.out.say("warning", f"watchdog: no action for {self.cfg.watchdog:.2f} s, "
                                    "stopping the wheels")
            self.out.put("motor/wheels", msgs.WheelCommand(
                t=self.t, seq=0, frame_seq=-1, action=-1, omega_r=0.0, omega_l=0.0,
                reason="watchdog"))
            self.stopped = True

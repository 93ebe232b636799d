"""Motor adapter: arbiter/action in, motor/wheels out; the realtime watchdog."""

from __future__ import annotations

import time
from collections.abc import Callable

from roboinfant import bus, msgs
from roboinfant.motor.core import MotorConfig, watchdog_expired, wheel_velocities


def setup(node: bus.Node, cfg: MotorConfig) -> Callable[[], None] | None:
    """Turn each action into wheel velocities; in realtime, stop when actions stop coming."""
    pub = node.publisher("motor/wheels")
    state = {"last": None, "stopped": True, "t": 0.0}

    def on_action(a: msgs.Action) -> None:
        wr, wl = wheel_velocities(cfg, a.action)
        pub.put(msgs.WheelCommand(t=a.t, seq=0, frame_seq=a.frame_seq, action=a.action,
                                  omega_r=wr, omega_l=wl, reason="action"))
        state.update(last=time.monotonic(), stopped=False, t=a.t)

    def tick() -> None:
        if not state["stopped"] and watchdog_expired(state["last"], time.monotonic(),
                                                     cfg.watchdog):
            node.log.warning("watchdog: no action for %.2f s, stopping the wheels", cfg.watchdog)
            pub.put(msgs.WheelCommand(t=state["t"], seq=0, frame_seq=-1, action=-1,
                                      omega_r=0.0, omega_l=0.0, reason="watchdog"))
            state["stopped"] = True

    node.subscribe("arbiter/action", on_action)
    return tick if cfg.clock == "realtime" else None

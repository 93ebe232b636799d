"""loop-lockstep: closed-loop steps per second, five services as processes on the bus, against
the same five cores composed in one process without the bus (the bus's whole cost on the loop);
each the median of three runs, the two ways alternating."""

from __future__ import annotations

import sys
import time

from benchmarks.common import report_loop
from roboinfant.arbiter.core import subsume
from roboinfant.learner.babble import Babbler
from roboinfant.motor.core import MotorConfig, wheel_velocities
from roboinfant.tracker.core import FlowTracker, TrackerConfig
from roboinfant.world_sim.core import World
from roboinfant.world_sim.envs import PRESETS
from tests.integration.harness import Collector, Up


def in_process(seconds: float) -> float:
    """Steps per second of world -> tracker -> babble -> subsumption -> motor in one loop."""
    world, tracker = World(PRESETS["empty"], seed=0), FlowTracker(TrackerConfig())
    babbler, mc = Babbler(seed=0), MotorConfig()
    k, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        tracker.update(world.render(), 0, k)
        action, _ = subsume(("babble",), {"babble": (babbler.next_action(), True)})
        world.step(*wheel_velocities(mc, action))
        k += 1
    return k / (time.perf_counter() - t0)


def over_bus(seconds: float, *up_args: str) -> float:
    """Steps per second of `roboinfant up` (babyhood, or the graph and flags of ``up_args``;
    lockstep), counted from motor/wheels after 100 of them."""
    with Up(*up_args, "--duration", "600") as up:
        col = Collector(up.session(), ["motor/wheels"])
        col.wait(lambda m: len(m["motor/wheels"]) >= 100, timeout=120.0)  # warmed up
        n0, t0 = len(col.snapshot("motor/wheels")), time.perf_counter()
        time.sleep(seconds)  # the measurement window itself
        n1, t1 = len(col.snapshot("motor/wheels")), time.perf_counter()
        col.close()
        up.stop()
    return (n1 - n0) / (t1 - t0)


def main(seconds: float = 4.0) -> int:
    report_loop("loop-lockstep", lambda: over_bus(seconds), lambda: in_process(seconds),
                target=400)
    return 0


if __name__ == "__main__":
    sys.exit(main())

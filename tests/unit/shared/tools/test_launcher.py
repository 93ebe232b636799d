"""The launcher's restart rules on real child processes (no bus: ``_watch`` alone)."""

import io
import subprocess
import sys
import time

from roboinfant.runtime.service import EXIT_DISMISSED
from roboinfant.tools.graph import Graph, ServiceSpec
from roboinfant.tools.launcher import Launcher


def launcher_with_one_child(max_restarts: int = 1) -> tuple[Launcher, io.StringIO]:
    out = io.StringIO()
    g = Graph("one", "a motor alone", "lockstep", (ServiceSpec("motor"),))
    return Launcher(g, "tcp/127.0.0.1:1", out=out, max_restarts=max_restarts), out


def exited_with(code: int) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-c", f"raise SystemExit({code})"])
    p.wait()
    return p


def test_a_standby_that_exits_before_it_ran_is_started_again_at_once_and_not_counted():
    lau, out = launcher_with_one_child(max_restarts=1)
    child = lau.children[0]
    child.proc = exited_with(EXIT_DISMISSED)
    before = time.monotonic()
    lau._watch()
    assert child.restarts == 0 and child.proc is None and child.next_start <= time.monotonic()
    assert child.next_start >= before and lau.failed is None
    assert "exited before it ran" in out.getvalue() and "restart 1/" not in out.getvalue()


def test_a_crash_is_counted_and_the_second_one_backs_off():
    lau, out = launcher_with_one_child(max_restarts=5)
    child = lau.children[0]
    for k, delay in enumerate((0.0, 0.25, 0.5)):
        child.proc = exited_with(1)
        t0 = time.monotonic()
        lau._watch()
        assert child.restarts == k + 1 and child.proc is None
        assert t0 + delay <= child.next_start <= time.monotonic() + delay
    assert "restart 3/5 in 0.50 s" in out.getvalue()


class Tokens:
    """A stand-in for the launcher's liveliness watcher: the token keys of each service."""

    def __init__(self) -> None:
        self.keys: dict[str, list[str]] = {}

    def keys_of(self, service: str) -> list[str]:
        return self.keys.get(service, [])


def state(pid: int, stopped: bool) -> str:
    """A process's state once it is (or is no longer) stopped, within 5 s (signals land
    asynchronously)."""
    deadline = time.monotonic() + 5
    while True:
        with open(f"/proc/{pid}/stat") as fh:
            st = fh.read().rsplit(")", 1)[1].split()[0]
        if (st == "T") == stopped or time.monotonic() > deadline:
            return st
        time.sleep(0.01)


def test_standbys_still_warming_are_paused_while_a_service_restarts_and_resumed_after():
    import os

    out = io.StringIO()
    g = Graph("two", "two services", "lockstep", (ServiceSpec("tracker"), ServiceSpec("motor")))
    lau = Launcher(g, "tcp/127.0.0.1:1", out=out)
    lau._live = tokens = Tokens()
    tracker, motor = lau.children
    sleeper = [sys.executable, "-c", "import time; time.sleep(60)"]
    tracker.proc, motor.spare = subprocess.Popen(sleeper), subprocess.Popen(sleeper)
    ready, says = os.pipe()
    motor.spare_ready = ready  # it has not said "warm": still importing
    try:
        tracker.restarts, tracker.restarting = 1, time.monotonic()
        assert lau._quiet_for_restarts() is True
        assert motor.spare_paused and state(motor.spare.pid, stopped=True) == "T"
        assert "standby motor pid=" in out.getvalue() and "paused while tracker restarts" in \
            out.getvalue()
        assert lau._quiet_for_restarts() is True  # its token is not there yet: still paused
        tokens.keys["tracker"] = [f"infant/r0/alive/tracker/host/{tracker.proc.pid}/zid"]
        assert lau._quiet_for_restarts() is False
        assert not motor.spare_paused and tracker.restarting is None
        assert state(motor.spare.pid, stopped=False) != "T" and "resumed" in out.getvalue()
    finally:
        os.close(says)
        lau._stop_listening(motor)
        for p in (tracker.proc, motor.spare):
            os.kill(p.pid, 18)  # SIGCONT, whatever happened
            p.kill()
            p.wait()


def test_a_graphs_added_service_runs_hosted_and_frame_0_waits_for_it():
    g = Graph("g", "", "lockstep", (ServiceSpec("world_sim"), ServiceSpec("tracker"),
                                    ServiceSpec("meter", ("--x", "1"), "", "/a/meter.py", "/a")))
    lau = Launcher(g, "tcp/127.0.0.1:1", out=io.StringIO())
    argv = {c.spec.name: c.argv for c in lau.children}
    assert argv["meter"][3:5] == ["roboinfant.runtime.hosted", "meter"] and argv["meter"][-2:] == [
        "--x", "1"]
    sim = argv["world_sim"]
    assert sim[sim.index("--wait-for") + 1:][:2] == ["tracker", "meter"]
    plain = Launcher(Graph("g", "", "lockstep", (ServiceSpec("world_sim"),
                                                 ServiceSpec("tracker"))),
                     "tcp/127.0.0.1:1", out=io.StringIO())
    assert "--wait-for" not in plain.children[0].argv  # the five: world_sim's own default

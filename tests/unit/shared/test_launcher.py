"""The launcher's restart rules on real child processes (no bus: ``_watch`` alone)."""

import io
import subprocess
import sys
import time

from roboinfant.graph import Graph, ServiceSpec
from roboinfant.launcher import Launcher
from roboinfant.service import EXIT_DISMISSED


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

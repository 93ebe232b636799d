"""Three hosts for real: network namespaces joined by veth links, a secured bus (mutual TLS and
access control), babyhood's graph split A (router, world_sim, motor, arbiter), B (tracker),
C (learner). Needs root (it creates the namespaces and addresses itself and removes them)."""

import os
import shutil
import subprocess
import sys
import time

import pytest

from roboinfant.messages import msgs
from roboinfant.recording import record
from tests.integration.harness import Collector, Up
from tests.integration.netns import A_B, A_C, A_ROOT, PORT, Hosts, graph_file, three

pytestmark = pytest.mark.skipif(
    os.geteuid() != 0 or shutil.which("ip") is None,
    reason="needs root and iproute2 to create network namespaces")

CLI = [sys.executable, "-m", "roboinfant.cli"]
FRAMES = 300
DATA = ["camera/frame", "tracker/flow", "behavior/babble", "arbiter/action", "motor/wheels",
        "sim/truth"]


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    d = tmp_path_factory.mktemp("netns")
    certs = str(d / "certs")
    r = subprocess.run(CLI + ["certs", certs, "--hosts", f"{A_ROOT},{A_B},{A_C}"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return d, certs, graph_file(d / "abc.toml", certs)


def test_three_namespaces_over_tls_record_what_one_host_records(setup):
    d, certs, g = setup
    one, abc = str(d / "one.mcap"), str(d / "abc.mcap")
    with Up(g, "--record", one, "--frames", str(FRAMES), "--seed", "3", certs=certs) as up:
        assert up.proc.wait(timeout=180) == 0
    with Hosts() as net:
        a = three(net, g, "--record", abc, "--frames", str(FRAMES), "--seed", "3")
        with a:
            with Up(g, "--host", "b", connect=f"tls/{A_B}:{PORT}", prefix=net.run("b")) as b, \
                    Up(g, "--host", "c", "--seed", "3", connect=f"tls/{A_C}:{PORT}",
                       prefix=net.run("c")) as c:
                assert a.proc.wait(timeout=240) == 0
                assert b.stop() == 0 and c.stop() == 0
        assert any("lost 0 (sequence gaps)" in line for line in a.lines)
        assert net.left_running() == []
    diff = subprocess.run(CLI + ["diff", one, abc, "--streams", *DATA], capture_output=True,
                          text=True, timeout=120)
    assert diff.returncode == 0, diff.stdout + diff.stderr
    assert f"equal ({FRAMES} messages)" in diff.stdout


def test_delay_and_loss_on_the_tracker_link_lose_nothing(setup):
    """20 ± 5 ms and 1 % loss on what host B sends: netem where the kernel has it, else the
    user-space relay of slow_link (a lost segment costs one retransmission timeout)."""
    d, certs, g = setup
    with Hosts() as net:
        probe = subprocess.run([*net.run("b"), "tc", "qdisc", "add", "dev", net.ifs["ba"],
                                "root", "netem", "delay", "20ms", "5ms", "loss", "1%"],
                               capture_output=True, text=True)
        relay = None
        b_router = f"tls/{A_B}:{PORT}"
        if probe.returncode != 0:  # no netem here: B's tracker goes through the relay
            relay = subprocess.Popen([*net.run("b"), sys.executable, "-m",
                                      "tests.integration.slow_link", "127.0.0.1:7450",
                                      f"{A_B}:{PORT}"], stdout=subprocess.PIPE, text=True)
            assert relay.stdout.readline().strip() == "ready"
            b_router = "tls/127.0.0.1:7450"
        try:
            rec = str(d / "netem.mcap")
            with three(net, g, "--record", rec, "--frames", "300", "--seed", "4") as a:
                with Up(g, "--host", "b", connect=b_router, prefix=net.run("b")) as b, \
                        Up(g, "--host", "c", "--seed", "4", connect=f"tls/{A_C}:{PORT}",
                           prefix=net.run("c")) as c:
                    assert a.proc.wait(timeout=300) == 0
                    assert b.stop() == 0 and c.stop() == 0
        finally:
            if relay is not None:
                relay.terminate()
                relay.wait(timeout=10)
        assert any("lost 0 (sequence gaps)" in line for line in a.lines)
        _, stats = record.info(rec)
        for stream in DATA:  # every frame's message on every data stream, none lost
            assert stats[f"infant/r0/{stream}"].count == 300, stream
            assert not stats[f"infant/r0/{stream}"].seqs.lost, stream
        assert net.left_running() == []


def test_cutting_the_learner_host_stops_the_wheels_and_restoring_it_resumes(setup):
    d, certs, g = setup
    with Hosts() as net:
        with three(net, g, "--clock", "realtime", "--duration", "120") as a:
            with Up(g, "--host", "b", connect=f"tls/{A_B}:{PORT}", prefix=net.run("b")) as b, \
                    Up(g, "--host", "c", connect=f"tls/{A_C}:{PORT}",
                       prefix=net.run("c")) as c:
                wheels: list[tuple[float, msgs.WheelCommand]] = []
                col = Collector(a.session(), ["motor/wheels"])
                col.wait(lambda m: sum(w.reason == "action" for w in m["motor/wheels"]) > 60,
                         timeout=60)
                net.link("c", "ca", "down")
                # the watchdog's 0.25 s is its unit test's (watchdog_expired); here: it fires
                col.wait(lambda m: any(w.reason == "watchdog" for w in m["motor/wheels"]),
                         timeout=5)
                wheels = col.snapshot("motor/wheels")
                stop = next(w for w in wheels if w.reason == "watchdog")
                assert stop.omega_r == 0.0 and stop.omega_l == 0.0
                n = len(wheels)
                time.sleep(1.0)  # the cut lasts a second
                net.link("c", "ca", "up")
                col.wait(lambda m: any(w.reason == "action" for w in m["motor/wheels"][n:]),
                         timeout=10)  # actions again once the link is back
                col.close()
                assert c.stop() == 0 and b.stop() == 0
            assert a.stop() == 0
        for up in (a, b, c):
            at = next((i for i, ln in enumerate(up.lines) if "Traceback" in ln), None)
            assert at is None, "\n".join(up.lines[max(0, at - 5):at + 25])
        assert net.left_running() == []

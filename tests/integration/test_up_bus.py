"""`roboinfant up` through real processes on a real bus: the messages, the introspection
commands, the clocks and the lockstep rules (supervision and restarts: test_up.py)."""

import json
import os
import signal
import socket
import subprocess
import sys
import time

import msgpack
import numpy as np

from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus
from tests.integration.harness import Collector, Up, alive, health_of

SERVICES = topics.SERVICES


def test_malformed_messages_are_counted_never_fatal():
    with Up("--duration", "600") as up:
        s = up.session()
        col = Collector(s, ["motor/wheels"])
        col.wait(lambda m: len(m["motor/wheels"]) >= 10)
        # what the babyhood graph's services subscribe to (pursuit streams have no reader here)
        subscribed = {"camera/frame": ("tracker",), "tracker/flow": ("learner",),
                      "behavior/babble": ("arbiter",), "arbiter/action": ("motor",),
                      "motor/wheels": ("world_sim",)}
        assert all(set(v) <= set(topics.lookup(k).subscribers) for k, v in subscribed.items())
        wrong_type = msgs.encode(msgs.Action(t=0, seq=0, frame_seq=0, action=1, source="x"))
        bad = [b"\x00\xff garbage", msgpack.packb({"_type": "Frame", "_v": 1}), wrong_type,
               msgpack.packb([1, 2, 3])]
        for stream in subscribed:
            for data in bad:
                if stream == "arbiter/action" and data is wrong_type:
                    continue  # that one is valid there
                s.put(topics.key(stream), data)
        for stream, subs in subscribed.items():
            for svc in subs:
                h = health_of(up, svc, lambda h, st=stream: h.rejected.get(st, 0) >= 3)
                assert h.rejected[stream] >= 3
        n = len(col.snapshot("motor/wheels"))
        col.wait(lambda m: len(m["motor/wheels"]) >= n + 30)
        assert not [line for line in up.lines if "exited with code" in line]
        assert all(len(p) == 1 for p in up.pids().values())
        col.close()
        assert up.stop() == 0


def test_introspection_commands():
    with Up("--duration", "600") as up:
        base = [sys.executable, "-m", "roboinfant.cli"]
        ep = ["--connect", up.endpoint]
        echo = subprocess.run(base + ["echo", "tracker/flow", "-n", "3", *ep],
                              capture_output=True, text=True, timeout=60)
        assert echo.returncode == 0, echo.stderr
        lines = echo.stdout.strip().splitlines()
        assert len(lines) == 3 and all('"type": "FlowField"' in x for x in lines)
        assert "float32[7, 7, 2]" in lines[0]
        hz = subprocess.run(base + ["hz", "camera/frame", "--seconds", "2", "-w", "50", *ep],
                            capture_output=True, text=True, timeout=60)
        assert hz.returncode == 0, hz.stderr
        window = [ln for ln in hz.stdout.splitlines() if "window 50" in ln]
        assert window and all(k in window[0] for k in ("min", "max", "std dev"))
        avg = [ln for ln in hz.stdout.splitlines() if "average rate" in ln][0]
        assert float(avg.split("average rate ")[1].split(" Hz")[0]) > 20
        truth = subprocess.run(base + ["echo", "sim/truth", "-n", "1", *ep],
                               capture_output=True, text=True, timeout=60)
        pose = json.loads(truth.stdout.strip().splitlines()[0])["pose"]
        assert isinstance(pose, list) and len(pose) == 3  # a small array in full
        js = subprocess.run(base + ["echo", "tracker/flow", "-n", "1", "--json", *ep],
                            capture_output=True, text=True, timeout=60)
        assert np.asarray(json.loads(js.stdout)["vectors"]).shape == (7, 7, 2)
        csv = subprocess.run(base + ["echo", "motor/wheels", "-n", "2", "--csv", *ep],
                             capture_output=True, text=True, timeout=60)
        rows = csv.stdout.strip().splitlines()
        assert rows[0].startswith("type,t,seq,frame_seq,action") and len(rows) == 3
        call = subprocess.run(base + ["call", "sim/reset", '{"env": "empty", "pose": [1, 2, 0]}',
                                      *ep], capture_output=True, text=True, timeout=60)
        assert call.returncode == 0, call.stderr
        assert '"ok": true' in call.stdout and '"type": "ResetReply"' in call.stdout
        refused = subprocess.run(base + ["call", "sim/reset", '{"env": "mars"}', *ep],
                                 capture_output=True, text=True, timeout=60)
        assert refused.returncode == 1 and "mars" in refused.stdout
        for junk in ('{"env": ', '{"colour": 1}', "[1]"):
            r = subprocess.run(base + ["call", "sim/reset", junk, *ep], capture_output=True,
                               text=True, timeout=60)
            assert r.returncode == 1 and r.stderr.count("\n") == 1, r.stderr
        before = health_of(up, "world_sim", lambda h: True).rejected.get("motor/wheels", 0)
        pub = subprocess.run(base + ["pub", "motor/wheels", '{"frame_seq": 3, "action": 0, '
                                     '"omega_r": 9, "omega_l": 9, "reason": "action"}', "-n",
                                     "3", *ep], capture_output=True, text=True, timeout=60)
        assert pub.returncode == 0 and "published 3 WheelCommand" in pub.stdout, pub.stderr
        # not from the robot's motor: world_sim counts them rejected and moves on
        health_of(up, "world_sim", lambda h: h.rejected.get("motor/wheels", 0) >= before + 3)
        tp = subprocess.run(base + ["topics", "--seconds", "2", *ep],
                            capture_output=True, text=True, timeout=60)
        assert tp.returncode == 0, tp.stderr
        for st in ("camera/frame", "tracker/flow", "motor/wheels", "world_sim/health"):
            assert st in tp.stdout
        bad = subprocess.run(base + ["echo", "no/such", *ep], capture_output=True, text=True,
                             timeout=60)
        assert bad.returncode == 1 and "unknown stream 'no/such'" in bad.stderr
        assert up.stop() == 0


def test_realtime_clock_and_motor_watchdog():
    with Up("--clock", "realtime", "--duration", "600") as up:
        col = Collector(up.session(), ["camera/frame", "motor/wheels"])
        col.wait(lambda m: len(m["camera/frame"]) >= 10)
        t0 = time.monotonic()
        col.wait(lambda m: len(m["camera/frame"]) >= 70)
        rate = 60 / (time.monotonic() - t0)  # wall-clock frames per second
        # realtime never runs ahead of the clock (a slow machine may make it slower: the rate
        # itself is the soak's and the benchmarks' to measure), and its sim time is 1/30 a frame
        assert rate < 36, rate
        ts = [f.t for f in col.snapshot("camera/frame")[-30:]]
        assert np.allclose(np.diff(ts), 1 / 30)
        seqs = [f.seq for f in col.snapshot("camera/frame")]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))
        # the arbiter falls silent (stopped: a crash's restart could outrun the watchdog): no
        # more actions, so the motor's watchdog stops the wheels; it resumes, and so do they
        arbiter = up.pids()["arbiter"][-1]
        os.kill(arbiter, signal.SIGSTOP)
        try:
            col.wait(lambda m: any(w.reason == "watchdog" for w in m["motor/wheels"]),
                     timeout=10)
        finally:
            os.kill(arbiter, signal.SIGCONT)
        stop = next(w for w in col.snapshot("motor/wheels") if w.reason == "watchdog")
        assert (stop.omega_r, stop.omega_l, stop.action) == (0.0, 0.0, -1)
        n = len(col.snapshot("motor/wheels"))
        col.wait(lambda m: any(w.reason == "action" for w in m["motor/wheels"][n:]), timeout=30)
        col.close()
        assert up.stop() == 0


def test_foreign_frame_and_late_world_sim_restart_keep_the_loop_at_full_rate():
    """A well-formed Frame from outside the loop, then kill -9 of world_sim after hundreds of
    frames (far beyond the join's window of 64): the lockstep loop goes on at full rate (it
    used to wait out 0.5 s per frame)."""
    with Up("--duration", "600", "--seed", "4") as up:
        session = up.session()
        col = Collector(session, ["camera/frame", "motor/wheels", "sim/event"])
        col.wait(lambda m: any(w.frame_seq >= 600 for w in m["motor/wheels"]), timeout=90)
        stray = msgs.Frame(t=1.0, seq=0, frame_seq=10**6, episode=0,
                           image=np.zeros((240, 320), np.uint8))
        session.put(topics.key("camera/frame"), msgs.encode(stray))
        n = len(col.snapshot("motor/wheels"))
        col.wait(lambda m: len(m["motor/wheels"]) >= n + 100, timeout=60)
        # the stall this guards against held each frame for want of its command: world_sim
        # says so on sim/event (kind held); none of these 100 frames was
        assert not [e for e in col.snapshot("sim/event") if e.kind == "held"], \
            "the loop held frames after a foreign frame"
        wheels = [w.frame_seq for w in col.snapshot("motor/wheels")[n:] if w.reason == "action"]
        assert 10**6 not in wheels  # not from the robot's world_sim: the tracker rejected it
        assert wheels == list(range(wheels[0], wheels[0] + len(wheels)))
        assert health_of(up, "tracker", lambda h: h.rejected.get("camera/frame", 0) >= 1)

        old = up.pids()["world_sim"][-1]
        start = len(up.lines)
        subprocess.run(["kill", "-9", str(old)], check=True)
        after = len(col.snapshot("motor/wheels"))  # the new world's commands come after these
        up.wait_line(r"\[launcher\] started world_sim pid=(\d+)", 30, start)
        col.wait(lambda m: any(f.frame_seq == 0 for f in m["camera/frame"][-50:]), timeout=30)
        events = len(col.snapshot("sim/event"))
        col.wait(lambda m: sum(w.frame_seq < 300 for w in m["motor/wheels"][after:]) >= 100,
                 timeout=60)
        # the new world_sim waits for each command: it holds none of the next 100 frames
        assert not [e for e in col.snapshot("sim/event")[events:] if e.kind == "held"], \
            "the loop held frames after world_sim restarted"
        col.close()
        assert up.stop() == 0


def test_a_stalled_service_is_waited_for_not_overtaken():
    """Lockstep: a service that stalls (SIGSTOP for 2 s, four times the 0.5 s a gone one is
    given) but stays alive is waited for: every frame still gets its own wheel command and
    world_sim holds none. A killed one is not waited for: world_sim holds and says why."""
    with Up("--duration", "600", "--seed", "7") as up:
        col = Collector(up.session(), ["motor/wheels", "sim/event"])
        col.wait(lambda m: len(m["motor/wheels"]) >= 100, timeout=60)
        for victim in ("learner", "tracker"):
            pid = up.pids()[victim][-1]
            start = len(up.lines)
            os.kill(pid, signal.SIGSTOP)
            try:
                up.wait_line(r"world_sim: the wheel command for frame \d+ is late; waiting", 10,
                             start)
                time.sleep(2.0)  # the stall being tested: no readiness signal to wait for
            finally:
                os.kill(pid, signal.SIGCONT)
            n = len(col.snapshot("motor/wheels"))
            col.wait(lambda m, n=n: len(m["motor/wheels"]) >= n + 50, timeout=30)
            assert up.pids()[victim][-1] == pid, f"{victim} was restarted, not waited for"
        wheels = [w.frame_seq for w in col.snapshot("motor/wheels")]
        assert wheels == list(range(wheels[0], wheels[0] + len(wheels)))  # one a frame, none held
        assert not [e for e in col.snapshot("sim/event") if e.kind == "held"]
        assert not [ln for ln in up.lines if "holding the last one" in ln]

        old = up.pids()["learner"][-1]
        start = len(up.lines)
        subprocess.run(["kill", "-9", str(old)], check=True)
        # the launcher's first restart is immediate: world_sim holds either because the learner
        # is gone or because the one that answers is a new learner; both name the learner
        up.wait_line(r"world_sim: no wheel command for frame \d+ \(learner (not alive|restarted "
                     r"since the frame went out)\); holding the last one", 30, start)
        col.wait(lambda m: any(e.kind == "held" and "learner" in e.detail
                               for e in m["sim/event"]), timeout=10)
        col.close()
        assert up.stop() == 0


def test_one_of_each_nodes_and_replace():
    """A second tracker is refused, naming the first; `nodes` lists the five; --replace takes
    over and the launcher does not restart the one it replaced."""
    with Up("--duration", "600", "--seed", "5") as up:
        first = up.pids()["tracker"][-1]
        cli = [sys.executable, "-m", "roboinfant.cli"]
        r = subprocess.run(cli + ["run", "tracker", "--connect", up.endpoint],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 3
        assert f"already alive on host {socket.gethostname()} (pid {first})" in r.stderr
        r = subprocess.run(cli + ["nodes", "--connect", up.endpoint], capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        rows = {line.split()[0]: int(line.split()[2]) for line in r.stdout.splitlines()[1:]}
        assert rows == {svc: up.pids()[svc][-1] for svc in SERVICES}
        col = Collector(up.session(), ["motor/wheels"])
        start = len(up.lines)
        new = subprocess.Popen(cli + ["run", "tracker", "--connect", up.endpoint, "--replace"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            up.wait_line(r"tracker was replaced by another instance", 30, start)
            assert not alive(first)
            n = len(col.snapshot("motor/wheels"))
            col.wait(lambda m: len(m["motor/wheels"]) >= n + 100, timeout=30)
            assert not [ln for ln in up.lines[start:] if "started tracker" in ln]
        finally:
            col.close()
            new.send_signal(signal.SIGINT)
            new.wait(timeout=10)
        assert up.stop() == 0


def test_the_standalone_router_takes_its_endpoints_from_a_zenohd_file(tmp_path, capsys):
    from roboinfant import cli
    from tests.integration.harness import free_endpoint
    endpoint = free_endpoint()
    conf = tmp_path / "zenoh.json5"
    conf.write_text('{ mode: "router", listen: { endpoints: ["' + endpoint + '"] } }\n')
    proc = subprocess.Popen([sys.executable, "-u", "-m", "roboinfant.cli", "router", "-c",
                             str(conf)], stdout=subprocess.PIPE, text=True)
    try:
        first = proc.stdout.readline()  # printed once the session listens
        assert f"listening on {endpoint} (config {conf})" in first, first
        session = bus.open_session(bus.BusConfig(connect=(endpoint,)))
        session.close()
    finally:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 0
        proc.stdout.close()
    bad = tmp_path / "bad.json5"
    bad.write_text("{ listen: [\n")
    assert cli.main(["router", "-c", str(bad)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"zenoh config file {bad}: line" in err
    assert cli.main(["router", "--listen", "tcp/0.0.0.0:7448"]) == 1
    assert "--insecure" in capsys.readouterr().err

"""`roboinfant up` through real processes on a real bus."""

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time

import msgpack
import numpy as np
import pytest

from roboinfant import bus, liveliness, msgs, topics
from tests.integration.harness import Collector, Up, alive, health_of

SERVICES = topics.SERVICES


def _chain_ok(col: Collector, n: int) -> None:
    col.wait(lambda m: len(m["motor/wheels"]) >= n, timeout=60)
    frames = {f.frame_seq for f in col.snapshot("camera/frame")}
    flows = {f.frame_seq for f in col.snapshot("tracker/flow")}
    wheels = [w.frame_seq for w in col.snapshot("motor/wheels") if w.reason == "action"]
    assert wheels == sorted(wheels)
    # our subscriptions start at slightly different moments: check from the first frame and
    # flow both of them saw on
    start = max(min(frames), min(flows))
    assert len([k for k in wheels if k >= start]) >= n // 2
    for k in [k for k in wheels[:-1] if k >= start]:
        assert k in frames and k in flows, f"frame {k}: wheel command without frame/flow"


def test_lockstep_chain_kill_restart_and_clean_stop():
    """A killed service comes back from its warm standby, which is replaced in turn."""
    with Up("--duration", "600", "--seed", "3", "--standby-after", "0.5") as up:
        col = Collector(up.session(), ["camera/frame", "tracker/flow", "motor/wheels"])
        _chain_ok(col, 60)
        frames = col.snapshot("camera/frame")
        seqs = [f.seq for f in frames]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # none lost, in order
        wheels = col.snapshot("motor/wheels")
        # lockstep: every frame's wheel command came back before the next frame went out
        assert [w.frame_seq for w in wheels] == list(range(wheels[0].frame_seq,
                                                           wheels[0].frame_seq + len(wheels)))

        # kill -9 each service in turn, twice: it is restarted from its standby (a process
        # already imported and warmed), then gets a new standby, and the loop goes on
        standbys = []
        for svc in [*SERVICES, *SERVICES]:
            spare = int(up.wait_line(rf"\[launcher\] standby {svc} pid=(\d+) warm", 60,
                                     up.last_line(rf"\[launcher\] started {svc} pid=")
                                     ).group(1))
            standbys.append(spare)
            old = up.pids()[svc][-1]
            start = len(up.lines)
            subprocess.run(["kill", "-9", str(old)], check=True)
            new = int(up.wait_line(rf"\[launcher\] started {svc} pid=(\d+) \(its standby\)",
                                   30, start).group(1))
            assert new == spare == up.pids()[svc][-1] and not alive(old)
            n = len(col.snapshot("motor/wheels"))
            col.wait(lambda m, n=n: len(m["motor/wheels"]) >= n + 30, timeout=60)
        # a standby that dies is replaced; the service it stood by never noticed
        spare = int(up.wait_line(r"\[launcher\] standby motor pid=(\d+) warm", 60,
                                 up.last_line(r"\[launcher\] started motor pid=")).group(1))
        start = len(up.lines)
        subprocess.run(["kill", "-9", str(spare)], check=True)
        up.wait_line(r"the standby of motor exited with code -9; another one follows", 30, start)
        up.wait_line(r"\[launcher\] standby motor pid=\d+ warm", 30, start)
        assert up.pids()["motor"][-1] == standbys[-1] and alive(standbys[-1])
        col.close()

        pids = [p for ps in up.pids().values() for p in ps] + standbys
        pids += [int(m.group(1)) for m in map(
            lambda ln: re.search(r"\[launcher\] standby \w+ pid=(\d+)", ln), up.lines) if m]
        # one standby imported at a time: each started after the one before said it was warm
        order = [ln.split("] ", 1)[1] for ln in up.lines
                 if re.search(r"\[launcher\] standby \w+ pid=\d+( warm)?$", ln)]
        assert all(a.endswith(" warm") != b.endswith(" warm")
                   for a, b in zip(order, order[1:], strict=False))
        assert up.stop(signal.SIGINT) == 0
        # every service stopped on SIGTERM, inside the grace period: none had to be killed
        assert not [ln for ln in up.lines if "did not stop in" in ln]
        assert not [p for p in pids if alive(p)]
        assert "stopped all services; exit code 0" in up.lines[-1]


def test_a_restart_handed_a_standby_still_warming_runs_it_and_counts_one_restart():
    """A crash while its standby is still importing: the restart takes the standby, which runs
    once it is warm (it does not exit for want of the pipe the launcher stopped reading), and
    nothing else is counted against the restart limit. ``--standby-after`` waits its seconds."""
    with Up("--duration", "600", "--standby-after", "1.5", "--max-restarts", "1") as up:
        ready = up.when(r"\[launcher\] ready:")
        spare = int(up.wait_line(r"\[launcher\] standby tracker pid=(\d+)$", 60).group(1))
        os.kill(spare, signal.SIGSTOP)  # held in its imports: it cannot have said "warm" yet
        try:
            assert not [ln for ln in up.lines if f"standby tracker pid={spare} warm" in ln]
            first = up.when(r"\[launcher\] standby \w+ pid=\d+$")
            assert first - ready >= 1.5  # --standby-after: none before its seconds
            start = len(up.lines)
            old = up.pids()["tracker"][-1]
            os.kill(old, signal.SIGKILL)
            up.wait_line(rf"\[launcher\] started tracker pid={spare} \(its standby, still "
                         "warming", 30, start)
        finally:
            os.kill(spare, signal.SIGCONT)
        up.wait_line(r"\[tracker +\] .*config", 60, start)  # it runs: its node opened
        h = health_of(up, "tracker", lambda h: h.pid == spare and
                      h.published.get("tracker/flow", 0) >= 30, timeout=60)
        assert h.pid == spare and alive(spare) and not alive(old)
        text = "\n".join(up.lines[start:])
        assert "restart 1/1" in text and "restart 2/" not in text and "giving up" not in text
        assert "exited before it ran" not in text and up.proc.poll() is None
        assert up.stop() == 0


def test_no_standby_starts_no_standby_process():
    """``--no-standby``: no standby line, and only the services are the launcher's children,
    also well past ``--standby-after``."""
    with Up("--duration", "600", "--no-standby", "--standby-after", "0.1") as up:
        health_of(up, "motor", lambda h: h.uptime > 3.0, timeout=60)
        assert not [ln for ln in up.lines if "[launcher] standby" in ln]
        pids = {p for ps in up.pids().values() for p in ps}
        assert set(up.children()) == pids and len(pids) == len(SERVICES)
        assert up.stop() == 0


def test_robot_duration_and_monitor_do_what_they_say():
    """``--robot`` puts every stream and token under its name, ``--duration`` stops the run by
    itself that long after ready (exit 0), and the monitor prints the robot's rates."""
    with Up("--robot", "r7", "--duration", "6", monitor=True) as up:
        mine = Collector(up.session(), ["camera/frame", "motor/wheels"], robot="r7")
        other = Collector(up.session(), ["camera/frame"], robot="r0")
        mine.wait(lambda m: len(m["motor/wheels"]) >= 20, timeout=60)
        assert up.proc.wait(timeout=60) == 0
        assert not other.snapshot("camera/frame")
        mine.close()
        other.close()
    ran = up.when(r"\[launcher\] duration of 6 s reached") - up.when(r"\[launcher\] ready:")
    assert ran >= 5.95, ran
    status = [ln for ln in up.lines if ln.startswith("── sim t=")]
    assert any(re.search(r"camera/frame [1-9]\d*/s", ln) for ln in status), status[-3:]


def test_ready_timeout_gives_up_on_services_not_alive_in_time():
    """``--ready-timeout``: services that cannot be alive that soon (their imports alone take
    longer) are named, the run fails, and nothing is left running."""
    up = Up("--ready-timeout", "0.3", "--duration", "5", ready_timeout=30)
    with pytest.raises(AssertionError):
        up.__enter__()
    assert up.proc.wait(timeout=30) == 1
    assert any(re.search(r"\[launcher\] not alive after 0 s: ", ln) for ln in up.lines)
    up.__exit__(None, None, None)
    assert not [p for ps in up.pids().values() for p in ps if alive(p)]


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


def test_a_service_that_keeps_crashing_backs_off_is_named_and_everything_stops():
    """Killed as soon as it is back, four times: restarted at once, then after 0.25 s and 0.5 s
    (the back-off doubling), then the launcher gives up on it."""
    with Up("--max-restarts", "3", "--duration", "600") as up:
        waited = []
        for k in range(4):  # killed four times: restarted three times, then it gives up
            start = len(up.lines)
            subprocess.run(["kill", "-9", str(up.pids()["motor"][-1])], check=True)
            if k < 3:
                up.wait_line(r"\[launcher\] started motor pid=", 30, start)
                waited.append(up.when(r"\[launcher\] started motor pid=", start)
                              - up.when(r"\[launcher\] motor exited with code -9", start))
                up.wait_line(r"\[motor +\] .*config", 30, start)
        assert up.proc.wait(timeout=30) == 1
    text = "\n".join(up.lines)
    assert "motor exited with code -9 and was restarted 3 times already; giving up" in text
    assert "restart 1/3 in 0.00 s" in text and waited[1] >= 0.24 and waited[2] >= 0.49, waited
    assert not [p for ps in up.pids().values() for p in ps if alive(p)]


def test_a_service_refusing_its_flags_is_not_restarted():
    up = Up("--max-restarts", "3", "--motor-args", "--quick -1", ready_timeout=60)
    with pytest.raises(AssertionError):
        up.__enter__()
    assert up.proc.wait(timeout=30) == 1
    text = "\n".join(up.lines)
    assert "motor refused its flags or files (exit code 2" in text and "restart 1/" not in text
    assert len(up.pids()["motor"]) == 1
    assert not [p for ps in up.pids().values() for p in ps if alive(p)]


def test_bad_graph_is_one_line_error(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text("[services.wheelie]\n")
    r = subprocess.run([sys.executable, "-m", "roboinfant.cli", "up", str(p)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert r.stderr.strip().count("\n") == 0 and "unknown service 'wheelie'" in r.stderr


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
        # the arbiter dies: no more actions, so the motor's watchdog stops the wheels
        subprocess.run(["kill", "-9", str(up.pids()["arbiter"][-1])], check=True)
        col.wait(lambda m: any(w.reason == "watchdog" for w in m["motor/wheels"]), timeout=10)
        stop = next(w for w in col.snapshot("motor/wheels") if w.reason == "watchdog")
        assert (stop.omega_r, stop.omega_l, stop.action) == (0.0, 0.0, -1)
        col.close()
        assert up.stop() == 0


def test_foreign_frame_and_late_world_sim_restart_keep_the_loop_at_full_rate():
    """A well-formed Frame from outside the loop, then kill -9 of world_sim after thousands of
    frames: the lockstep loop goes on at full rate (it used to wait out 0.5 s per frame)."""
    with Up("--duration", "600", "--seed", "4") as up:
        session = up.session()
        col = Collector(session, ["camera/frame", "motor/wheels", "sim/event"])
        col.wait(lambda m: any(w.frame_seq >= 2000 for w in m["motor/wheels"]), timeout=90)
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
        up.wait_line(r"\[launcher\] started world_sim pid=(\d+)", 30, start)
        col.wait(lambda m: any(f.frame_seq == 0 for f in m["camera/frame"][-50:]), timeout=30)
        events = len(col.snapshot("sim/event"))
        col.wait(lambda m: sum(w.frame_seq < 1000 for w in m["motor/wheels"][-400:]) >= 100,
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


def test_kill_9_of_each_service_after_thousands_of_frames():
    """Each in turn: the launcher restarts it; once its token is back world_sim waits for each
    command again and holds none (world_sim's case is the test above)."""
    with Up("--duration", "600", "--seed", "6") as up:
        session = up.session()
        live = liveliness.Liveliness(session, topics.DEFAULT_ROBOT)
        col = Collector(session, ["motor/wheels", "sim/event"])
        col.wait(lambda m: any(w.frame_seq >= 2000 for w in m["motor/wheels"]), timeout=90)
        for victim in ("tracker", "learner", "arbiter", "motor"):
            old = up.pids()[victim][-1]
            start = len(up.lines)
            subprocess.run(["kill", "-9", str(old)], check=True)
            new = int(up.wait_line(rf"\[launcher\] started {victim} pid=(\d+)", 30,
                                   start).group(1))
            deadline = time.monotonic() + 60
            while not any(liveliness.token_where(k) == (socket.gethostname(), new)
                          for k in live.keys_of(victim)):
                assert time.monotonic() < deadline, f"the new {victim} never came alive"
                time.sleep(0.02)
            n = len(col.snapshot("motor/wheels"))
            col.wait(lambda m, n=n: sum(w.reason == "action"
                                        for w in m["motor/wheels"][n:]) >= 100, timeout=60)
            # with the new one alive, world_sim waits for each frame's command again: after the
            # frame in flight when its token came, none of these 100 was held
            first = next(w.frame_seq for w in col.snapshot("motor/wheels")[n:]
                         if w.reason == "action")
            late = [e for e in col.snapshot("sim/event") if e.kind == "held"
                    and e.frame_seq > first + 1]
            assert not late, f"the loop did not follow the new {victim}: {late[:2]}"
            tail = [w.frame_seq for w in col.snapshot("motor/wheels")[-50:]
                    if w.reason == "action"]
            assert tail == list(range(tail[0], tail[0] + len(tail)))  # one a frame, in order
        live.close()
        col.close()
        assert up.stop() == 0


def test_one_of_each_nodes_and_replace():
    """A second tracker is refused, naming the first; `nodes` lists the five; --replace takes
    over and the launcher does not restart the one it replaced."""
    import socket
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


def test_ctrl_c_before_the_asked_frames_is_not_a_clean_run():
    with Up("--frames", "1000000") as up:  # far more frames than the test waits for
        up.wait_line(r"\[launcher\] ready:", 60)
        assert up.stop(signal.SIGINT) == 130  # interrupted: the run is short
    assert any("came before world_sim's 1000000 frames: the run is short" in line
               for line in up.lines)
    with Up("--duration", "600") as up:  # no frames asked for: Ctrl-C is the clean stop
        assert up.stop(signal.SIGINT) == 0

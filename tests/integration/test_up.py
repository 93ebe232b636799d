"""`roboinfant up` through real processes on a real bus."""

import os
import re
import signal
import socket
import subprocess
import sys
import time

import pytest

from roboinfant.messages import topics
from roboinfant.runtime import liveliness
from tests.integration.harness import Collector, Up, alive, cmdline, health_of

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


def test_robot_duration_monitor_and_no_standby_do_what_they_say():
    """``--robot`` puts every stream and token under its name, ``--duration`` stops the run by
    itself that long after ready (exit 0), the monitor prints the robot's rates, and
    ``--no-standby`` starts no standby (no line, only the services are the launcher's
    children), also well past ``--standby-after``."""
    with Up("--robot", "r7", "--duration", "6", "--no-standby", "--standby-after", "0.1",
            monitor=True) as up:
        mine = Collector(up.session(), ["camera/frame", "motor/wheels"], robot="r7")
        other = Collector(up.session(), ["camera/frame"], robot="r0")
        mine.wait(lambda m: len(m["motor/wheels"]) >= 20, timeout=60)
        health_of(up, "motor", lambda h: h.uptime > 3.0, timeout=60, robot="r7")
        # on one host the frames reach the tracker through shared memory, by default
        health_of(up, "tracker", lambda h: h.shared.get("camera/frame", 0) > 0, timeout=30,
                  robot="r7")
        pids = {p for ps in up.pids().values() for p in ps}
        assert set(up.children()) == pids and len(pids) == len(SERVICES)
        assert up.proc.wait(timeout=60) == 0
        assert not [ln for ln in up.lines if "[launcher] standby" in ln]
        assert not other.snapshot("camera/frame")
        mine.close()
        other.close()
    ran = up.when(r"\[launcher\] duration of 6 s reached") - up.when(r"\[launcher\] ready:")
    assert ran >= 5.95, ran
    status = [ln for ln in up.lines if ln.startswith("── sim t=")]
    assert any(re.search(r"camera/frame [1-9]\d*/s", ln) for ln in status), status[-3:]


def test_no_shm_reaches_every_service(tmp_path):
    """``up --no-shm``: every service is started with it, the recorder too, and the frames
    reach the tracker and the recorder over the network, none through shared memory."""
    with Up("--no-shm", "--duration", "30", "--record", str(tmp_path / "r.mcap")) as up:
        for svc in ("tracker", "recorder"):
            h = health_of(up, svc, lambda h: h.received.get("camera/frame", 0) >= 100,
                          timeout=60)
            assert not h.shared, (svc, h.shared)
        for name, pids in up.pids().items():
            for pid in pids:
                assert b"--no-shm" in cmdline(pid), name
        assert up.stop() == 0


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


def test_kill_9_of_each_service_after_hundreds_of_frames():
    """Each in turn: the launcher restarts it; once its token is back world_sim waits for each
    command again and holds none (world_sim's case is the test above)."""
    with Up("--duration", "600", "--seed", "6") as up:
        session = up.session()
        live = liveliness.Liveliness(session, topics.DEFAULT_ROBOT)
        col = Collector(session, ["motor/wheels", "sim/event"])
        # far beyond the join's window of 64 frames: a restarted publisher starts from 0
        col.wait(lambda m: any(w.frame_seq >= 600 for w in m["motor/wheels"]), timeout=90)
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


def test_ctrl_c_before_the_asked_frames_is_not_a_clean_run():
    with Up("--frames", "1000000") as up:  # far more frames than the test waits for
        up.wait_line(r"\[launcher\] ready:", 60)
        assert up.stop(signal.SIGINT) == 130  # interrupted: the run is short
    assert any("came before world_sim's 1000000 frames: the run is short" in line
               for line in up.lines)
    with Up("--duration", "600") as up:  # no frames asked for: Ctrl-C is the clean stop
        assert up.stop(signal.SIGINT) == 0

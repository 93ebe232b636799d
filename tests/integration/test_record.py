"""Record, inspect, replay, diff, recover and fit through real processes and real files."""

import contextlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from mcap.reader import make_reader

from roboinfant import cli
from roboinfant.messages import msgs, topics
from roboinfant.recording import record
from roboinfant.runtime import bus, liveliness
from tests.integration.harness import Collector, Up, alive, free_endpoint, health_of

FRAMES = 1500
CLI = [sys.executable, "-m", "roboinfant.cli"]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("rec") / "run.mcap")
    with Up("--record", path, "--frames", str(FRAMES), "--seed", "2",
            "--learner-args", "--hold 8") as up:
        assert up.proc.wait(timeout=180) == 0  # stops by itself after its frames
    assert any("lost 0 (sequence gaps)" in line for line in up.lines)
    return path


def test_info_counts_match_what_was_published(recording, capsys):
    assert cli.main(["info", recording]) == 0
    out = capsys.readouterr().out
    rec, stats = record.info(recording)
    for stream in ("camera/frame", "tracker/flow", "behavior/babble", "arbiter/action",
                   "motor/wheels", "sim/truth"):
        s = stats[f"infant/r0/{stream}"]
        assert s.count == FRAMES, stream
        assert not s.seqs.lost
    assert "indexed" in out and "metadata roboinfant.run" in out and "graph: babyhood" in out
    assert rec.problem is None
    with open(recording, "rb") as fh:  # enough to rerun it: up's flags and every service's
        meta = next(m for m in make_reader(fh).iter_metadata() if m.name == "roboinfant.run")
    run = json.loads(meta.metadata["run"])
    assert "--frames" in run["up"] and "--hold" in " ".join(run["services"]["learner"])
    assert set(run["services"]) == {"world_sim", "tracker", "learner", "arbiter", "motor"}
    assert cli.main(["cat", recording, "--streams", "sim/event", "--json", "-n", "2"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2 and all(json.loads(ln)["type"] == "SimEvent" for ln in lines)


def test_babyhood_fit_numbers(recording, tmp_path, capsys):
    model = tmp_path / "m.npz"
    figs = tmp_path / "figs"
    assert cli.main(["babyhood", "fit", recording, "-o", str(model), "--figures",
                     str(figs)]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    vals = dict(kv.split("=") for kv in last.split()[1:])
    assert float(vals["top2_energy"]) >= 0.95
    assert float(vals["r2_forward"]) >= 0.97 and float(vals["r2_turn"]) >= 0.97
    assert sorted(os.listdir(figs)) == ["fig5_singular_values.png", "fig6_principal_motions.png",
                                        "fig7_actions.png"]
    with np.load(model) as z:
        assert z["pmvf"].shape == (25, 49, 2) and z["coeffs"].shape == (25, 2)


def test_replay_with_replace_tracker_recomputes_flow_bit_for_bit(recording, tmp_path):
    again = str(tmp_path / "again.mcap")
    graph = tmp_path / "tracker.toml"
    graph.write_text("name = 'tracker-only'\n[services.tracker]\n")
    with Up(str(graph), "--record", again, "--duration", "600") as up:
        r = subprocess.run(CLI + ["replay", recording, "--replace", "tracker",
                                  "--streams", "camera/frame", "--connect", up.endpoint],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert f"replayed {FRAMES} messages" in r.stdout
        health_of(up, "recorder", lambda h: h.received.get("tracker/flow", 0) >= FRAMES,
                  timeout=60)
        # the replayed frames reached the recorder through shared memory (`up --no-shm`: none)
        health_of(up, "recorder", lambda h: h.shared.get("camera/frame", 0) > 0, timeout=30)
        assert up.stop() == 0
    d = subprocess.run(CLI + ["diff", recording, again, "--streams", "tracker/flow"],
                       capture_output=True, text=True, timeout=120)
    assert d.returncode == 0, d.stdout + d.stderr
    assert f"equal ({FRAMES} messages)" in d.stdout
    d2 = subprocess.run(CLI + ["diff", recording, again, "--streams", "motor/wheels"],
                        capture_output=True, text=True, timeout=120)
    assert d2.returncode == 1 and "DIFFERENT" in d2.stdout


def test_an_lz4_recording_split_in_parts_holds_the_same_messages(recording, tmp_path, capsys):
    """`up --record --compression lz4 --max-size 20`: the lockstep run the fixture recorded
    with the default (zstd) into one file, the same seed and flags, as a directory of lz4
    parts of about 20 MB; `diff`, `info`, `cat`, `babyhood fit` and `recover` take the set (its
    directory or its first part) as one recording, message for message."""
    lz4 = str(tmp_path / "run-lz4.mcap")
    with Up("--record", lz4, "--compression", "lz4", "--max-size", "20", "--frames",
            str(FRAMES), "--seed", "2", "--learner-args", "--hold 8") as up:
        assert up.proc.wait(timeout=180) == 0
    folder = str(tmp_path / "run-lz4")
    assert any(f"to {folder} (" in ln and " parts)" in ln for ln in up.lines), up.lines[-5:]
    files = record.files_of(folder)
    assert len(files) >= 3 and files[0].endswith("run-lz4_0000.mcap")
    for f in files:  # each part whole and indexed, about its size
        with open(f, "rb") as fh:
            assert {c.compression for c in make_reader(fh).get_summary().chunk_indexes} == {
                "lz4"}
    assert all(os.path.getsize(f) >= 20e6 for f in files[:-1])
    for stream in ("camera/frame", "tracker/flow", "motor/wheels"):
        d = subprocess.run(CLI + ["diff", recording, folder, "--streams", stream],
                           capture_output=True, text=True, timeout=120)
        assert d.returncode == 0 and f"equal ({FRAMES} messages)" in d.stdout, d.stdout
    assert cli.main(["info", files[0]]) == 0
    out = capsys.readouterr().out
    assert f"parts: {len(files)}" in out and "graph: babyhood" in out
    assert re.search(rf"infant/r0/camera/frame\s+Frame\s+{FRAMES}\s", out)
    assert cli.main(["cat", folder, "--streams", "motor/wheels", "--csv"]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == FRAMES + 1
    fit = [str(tmp_path / "a.npz"), str(tmp_path / "b.npz")]
    assert cli.main(["babyhood", "fit", recording, "-o", fit[0]]) == 0
    assert cli.main(["babyhood", "fit", folder, "-o", fit[1]]) == 0
    with np.load(fit[0]) as a, np.load(fit[1]) as b:
        assert np.array_equal(a["pmvf"], b["pmvf"])
    os.unlink(files[1])  # a middle part lost: the rest is read, and the line says where
    r = subprocess.run(CLI + ["info", folder], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and r.stderr.count("\n") == 1
    assert "run-lz4_0001.mcap missing: time jumps from" in r.stderr
    whole = str(tmp_path / "whole.mcap")
    assert cli.main(["recover", folder, "-o", whole]) == 0
    assert "run-lz4_0001.mcap missing" in capsys.readouterr().out
    bad = subprocess.run(CLI + ["up", "--max-size", "20", "--frames", "5"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode != 0 and "--max-size: only with --record" in bad.stderr


def test_a_slow_subscriber_gets_a_replays_last_messages_after_it_has_exited(recording):
    """A replay exits right after its last put; what a slow subscriber has not read yet must
    still reach it. (Its frames are buffers of its shared-memory pool, which die with it: it
    waits until they are all back; and closing the session dropped what was still in its own
    send queue behind the blocked router: the tail of a replay went missing behind a busy
    tracker.)"""
    router = bus.open_session(bus.BusConfig(mode="router", listen=(endpoint := free_endpoint(),)))
    sub_session = bus.open_session(bus.BusConfig(connect=(endpoint,)))
    got: list[int] = []
    done = threading.Condition()

    def slow(sample) -> None:  # a subscriber that takes 30 ms a frame: the frames queue up
        time.sleep(0.03)
        with done:
            got.append(msgs.decode(sample.payload.to_bytes(), msgs.Frame).frame_seq)
            done.notify_all()
    try:
        sub = sub_session.declare_subscriber(topics.key("camera/frame"), slow)
        r = subprocess.run(CLI + ["replay", recording, "--fast", "--streams", "camera/frame",
                                  "--end", "0.6", "--connect", endpoint],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        sent = int(r.stdout.split("replayed ")[1].split()[0])
        assert sent > 50  # seconds of backlog behind the subscriber
        with done:  # the replay has exited: the rest is on its way or lost
            if not done.wait_for(lambda: len(got) >= sent, timeout=60):
                lost = sorted(set(range(min(got, default=0), min(got, default=0) + sent))
                              - set(got))
                raise AssertionError(f"{sent - len(got)} of {sent} frames lost, frame_seq "
                                     f"{lost[:3]} .. {lost[-3:]} (the first was {min(got)})")
        assert got == sorted(got) and len(set(got)) == sent
        sub.undeclare()
    finally:
        sub_session.close()
        router.close()


def test_replay_sends_frames_from_shared_memory_and_no_shm_over_the_network(recording):
    """A replay's frames reach a subscriber on the same host as buffers of its shared-memory
    pool; with --no-shm every one comes over the network, and every one comes either way."""
    router = bus.open_session(bus.BusConfig(mode="router", listen=(endpoint := free_endpoint(),)))
    sub_session = bus.open_session(bus.BusConfig(connect=(endpoint,)))
    seen: list[bool] = []  # per frame: came in shared memory
    lock = threading.Condition()

    def on(sample) -> None:
        with lock:
            seen.append(sample.payload.as_shm() is not None)
            lock.notify_all()
    try:
        sub = sub_session.declare_subscriber(topics.key("camera/frame"), on)
        for flags, shared in (((), True), (("--no-shm",), False)):
            with lock:
                seen.clear()
            r = subprocess.run(CLI + ["replay", recording, "--fast", "--streams", "camera/frame",
                                      "--end", "0.5", "--connect", endpoint, *flags],
                               capture_output=True, text=True, timeout=120)
            assert r.returncode == 0, r.stderr
            sent = int(r.stdout.split("replayed ")[1].split()[0])
            assert sent > 10
            with lock:  # the replay waited for its buffers: every frame is here or on its way
                lock.wait_for(lambda n=sent: len(seen) >= n, timeout=30)
                assert len(seen) == sent, (flags, len(seen), sent)
                assert all(seen) if shared else not any(seen), (flags, sum(seen), sent)
        sub.undeclare()
    finally:
        sub_session.close()
        router.close()


def _recorded(path: str, stream: str, start: float, end: float) -> list[tuple[float, int]]:
    """(seconds from the stream's first message, seq) of a recording's window of one stream."""
    got = [(m.log_time, m.sequence) for _, m in record.messages(path, [topics.key(stream)])]
    return [((t - got[0][0]) / 1e9, sq) for t, sq in got if start <= (t - got[0][0]) / 1e9 <= end]


def test_replay_options_do_what_they_say(recording):
    """--rate scales the recorded timing (both ways), --start/--end pick the window,
    --streams only those, --loop plays the window again until stopped."""
    router = bus.open_session(bus.BusConfig(mode="router", listen=(endpoint := free_endpoint(),)))
    sub_session = bus.open_session(bus.BusConfig(connect=(endpoint,)))
    heard: list[tuple[float, str, int]] = []
    cond = threading.Condition()

    def on(sample) -> None:
        with cond:
            heard.append((time.monotonic(), str(sample.key_expr).split("r0/", 1)[1],
                          sample.source_info.source_sn if sample.source_info else -1))
            cond.notify_all()

    def replay(*flags: str) -> list[tuple[float, str, int]]:
        with cond:
            heard.clear()
        r = subprocess.run(CLI + ["replay", recording, *flags, "--connect", endpoint],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        sent = int(r.stdout.split("replayed ")[1].split()[0])
        with cond:
            assert cond.wait_for(lambda: len(heard) >= sent, timeout=30), (len(heard), sent)
            return list(heard)
    try:
        sub = sub_session.declare_subscriber(topics.key("**"), on)
        # small messages where the bound is from above (a loaded machine sends them on time)
        want = _recorded(recording, "motor/wheels", 1.0, 3.0)
        got = replay("--rate", "4", "--start", "1", "--end", "3", "--streams", "motor/wheels")
        assert {st for _, st, _ in got} == {"motor/wheels"} and len(got) == len(want) > 50
        span_rec, span_got = want[-1][0] - want[0][0], got[-1][0] - got[0][0]
        assert 0.15 * span_rec < span_got < 0.6 * span_rec, (span_got, span_rec)  # 1/4
        want = _recorded(recording, "camera/frame", 0.0, 0.4)
        got = replay("--rate", "0.5", "--end", "0.4", "--streams", "camera/frame")
        assert len(got) == len(want) > 5 and {st for _, st, _ in got} == {"camera/frame"}
        assert got[-1][0] - got[0][0] >= 1.6 * (want[-1][0] - want[0][0])  # twice as long
        with cond:
            heard.clear()
        n = len(_recorded(recording, "motor/wheels", 0.0, 0.2))
        p = subprocess.Popen(CLI + ["replay", recording, "--fast", "--loop", "--end", "0.2",
                                    "--streams", "motor/wheels", "--connect", endpoint],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            with cond:  # the window, three times over
                assert cond.wait_for(lambda: len(heard) >= 3 * n, timeout=60), len(heard)
            p.send_signal(signal.SIGINT)
            out, err = p.communicate(timeout=30)
        finally:
            if p.poll() is None:
                p.kill()
                p.communicate()
        assert p.returncode == 0, err
        assert int(out.split("replayed ")[1].split()[0]) >= 3 * n
        sub.undeclare()
    finally:
        sub_session.close()
        router.close()


def _recorder_ready(watch: liveliness.Liveliness, p: subprocess.Popen) -> None:
    """Wait until the recorder ``p``'s token (its pid in it) is on the bus: it has
    subscribed."""
    deadline = time.monotonic() + 60
    while not any((liveliness.token_where(k) or ("", -1))[1] == p.pid
                  for k in watch.keys_of("recorder")):
        assert time.monotonic() < deadline and p.poll() is None, "no recorder token"
        time.sleep(0.02)


@contextlib.contextmanager
def _watched_bus():
    """A router on a free loopback port and a session watching its tokens: (endpoint, watch),
    all closed after."""
    router = bus.open_session(bus.BusConfig(mode="router", listen=(endpoint := free_endpoint(),)))
    watch_session = bus.open_session(bus.BusConfig(connect=(endpoint,)))
    watch = liveliness.Liveliness(watch_session, topics.DEFAULT_ROBOT)
    try:
        yield endpoint, watch
    finally:
        watch.close()
        watch_session.close()
        router.close()


@contextlib.contextmanager
def _recorder(endpoint: str, watch: liveliness.Liveliness, *flags: str):
    """`roboinfant record FLAGS` on the bus at ``endpoint``, once it has subscribed; killed
    after if it still runs."""
    p = subprocess.Popen(CLI + ["record", *flags, "--connect", endpoint],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        _recorder_ready(watch, p)
        yield p
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()


def _stopped(p: subprocess.Popen) -> str:
    """Ctrl-C to the recorder ``p``: its output once it has closed its file and exited."""
    p.send_signal(signal.SIGINT)
    return p.communicate(timeout=60)[0]


def test_record_options_do_what_they_say(recording, tmp_path):
    """`record --streams` keeps only those streams; a file already there is never written over
    (the recording goes to NAME.1.mcap) unless `--overwrite`; each time every message the
    recorder heard is in the file."""
    out = tmp_path / "r.mcap"
    out.write_bytes(b"a file of the user's")

    def recorder(*flags: str) -> tuple[str, int]:
        """A recorder with ``flags`` during one replay of half a second: (its summary line, the
        messages the replay sent)."""
        with _recorder(endpoint, watch, "-o", str(out), *flags) as p:
            r = subprocess.run(CLI + ["replay", recording, "--fast", "--end", "0.5", "--streams",
                                      "camera/frame", "motor/wheels", "--connect", endpoint],
                               capture_output=True, text=True, timeout=120)
            assert r.returncode == 0, r.stderr
            text = _stopped(p)
        assert p.returncode == 0, text
        return text.strip().splitlines()[-1], int(r.stdout.split("replayed ")[1].split()[0])
    with _watched_bus() as (endpoint, watch):
        # the replay's window: half a second from the first of the two streams' messages
        times = {st: [m.log_time for _, m in record.messages(recording, [topics.key(st)])]
                 for st in ("camera/frame", "motor/wheels")}
        t0 = min(ts[0] for ts in times.values())
        want = sum((t - t0) / 1e9 <= 0.5 for t in times["motor/wheels"])
        line, _ = recorder("--streams", "motor/wheels")
        assert out.read_bytes() == b"a file of the user's"  # kept
        second = tmp_path / "r.1.mcap"
        assert f"to {second};" in line
        _, stats = record.info(str(second))
        assert set(stats) == {"infant/r0/motor/wheels"} and stats[
            "infant/r0/motor/wheels"].count == want
        line, sent = recorder("--overwrite")
        assert f"to {out};" in line
        _, stats = record.info(str(out))
        assert {"infant/r0/motor/wheels", "infant/r0/camera/frame"} <= set(stats)
        assert sum(stats[k].count for k in ("infant/r0/motor/wheels",
                                            "infant/r0/camera/frame")) == sent


def test_pause_and_resume_leave_gaps_the_file_and_info_name(recording, tmp_path):
    """`record --start-paused` writes nothing until `call recorder/resume`; `call
    recorder/pause` stops it again; the file holds only what came while it ran, a RecorderEvent
    where each pause and resume happened, and no loss; `info` lists the gaps; a pause of a
    paused recorder is one line and exit 1; `replay --skip-gaps` plays the file."""
    out = str(tmp_path / "paused.mcap")

    def call(name: str) -> subprocess.CompletedProcess:
        return subprocess.run(CLI + ["call", name, "--connect", endpoint, "--json"],
                              capture_output=True, text=True, timeout=60)

    def traffic() -> int:
        r = subprocess.run(CLI + ["replay", recording, "--fast", "--end", "0.5", "--streams",
                                  "motor/wheels", "--connect", endpoint],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        return int(r.stdout.split("replayed ")[1].split()[0])
    with _watched_bus() as (endpoint, watch), _recorder(
            endpoint, watch, "-o", out, "--start-paused", "--streams", "motor/wheels") as p:
        traffic()  # paused from the start: none of it
        r = call("recorder/resume")
        assert r.returncode == 0 and json.loads(r.stdout)["ok"], r.stdout + r.stderr
        kept = traffic()
        assert json.loads(call("recorder/pause").stdout)["paused"] is True
        again = call("recorder/pause")
        assert again.returncode == 1 and json.loads(again.stdout)["error"] == "already paused"
        traffic()  # paused: none of it
        assert json.loads(call("recorder/resume").stdout)["ok"]
        kept += traffic()  # after the gap
        text = _stopped(p)
        assert p.returncode == 0, text
        _check_paused_file(out, text, kept, endpoint)


def _check_paused_file(out: str, text: str, kept: int, endpoint: str) -> None:
    """The file of the pause test: only what came while it ran, the events, the gaps."""
    assert "; 2 pauses, " in text and "lost 0 (sequence gaps)" in text, text
    wheels = [m for _, m in record.messages(out, [topics.key("motor/wheels")])]
    assert len(wheels) == kept
    events = [msgs.decode(m.data) for _, m in record.messages(out, [topics.key("recorder/event")])]
    assert [e.kind for e in events] == ["pause", "resume", "pause", "resume"]
    assert events[3].dropped == events[1].dropped == kept // 2  # each pause's traffic
    paused = record.gaps(out)  # from the start (the file's first message is that pause)
    assert len(paused) == 2
    gap_s = sum(g.resumed_ns - g.paused_ns for g in paused) / 1e9
    spans = {}
    for flags in ((), ("--skip-gaps",)):  # the timeline replayed: with the gap, and without
        r = subprocess.run(CLI + ["replay", out, "--fast", *flags, "--connect", endpoint],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0 and f"replayed {kept + 4} messages" in r.stdout, r.stderr
        spans[flags] = float(r.stdout.split(" over ")[1].split(" s ")[0])
    assert spans[()] - spans[("--skip-gaps",)] == pytest.approx(gap_s, abs=0.02)
    info = subprocess.run(CLI + ["info", out], capture_output=True, text=True, timeout=60)
    assert info.returncode == 0 and "gaps: 2 (the recording paused)" in info.stdout, info.stdout
    lost = re.search(r"infant/r0/motor/wheels\s+WheelCommand\s+(\d+)\s+\S+\s+\S+\s+(\d+)",
                     info.stdout)
    assert lost and int(lost.group(1)) == kept and lost.group(2) == "0"


@pytest.mark.alone  # the loss it bounds grows with the recorder's backlog under another's load
def test_killed_recorder_loses_at_most_its_flush_period_and_a_chunk(tmp_path):
    path = str(tmp_path / "killed.mcap")
    # a camera's pace, 200 fps (15 MB/s): the promise is the flush period's, not the disk's speed
    # (unpaced, the world outran a slow CI disk and the unwritten backlog was lost too)
    with Up("--duration", "600", "--clock", "realtime", "--world-sim-args", "--rate 200") as up:
        rec = subprocess.Popen(CLI + ["record", "-o", path, "--connect", up.endpoint],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            health_of(up, "recorder", lambda h: h.received.get("camera/frame", 0) > 300)
            col = Collector(up.session(), ["camera/frame"])
            col.wait(lambda m: len(m["camera/frame"]) >= 200)
            last_seen = col.snapshot("camera/frame")[-1].seq  # what had been sent at the kill
            rec.send_signal(signal.SIGKILL)
            rec.wait(timeout=10)
            rate = health_of(up, "world_sim", lambda h: h.uptime > 0).published["camera/frame"]
            col.close()
        finally:
            if rec.poll() is None:
                rec.kill()
            rec.wait()
        assert up.stop() == 0
    assert not alive(rec.pid) and rate > 0
    bad = subprocess.run(CLI + ["info", path], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().count("\n") == 0 and "damaged" in bad.stderr
    good = str(tmp_path / "good.mcap")
    r = subprocess.run(CLI + ["recover", path, "-o", good], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    rec_info, stats = record.info(good)
    assert rec_info.problem is None
    frames = stats["infant/r0/camera/frame"]
    # what the recorder had flushed reaches to within its flush period (0.5 s) and one chunk
    # of the kill (a chunk holds CHUNK_BYTES; a frame is 76.8 kB)
    per_second = frames.rate
    got_last = max(m.sequence for _, m in record.messages(good, ["infant/r0/camera/frame"]))
    chunk = record.CHUNK_BYTES // (320 * 240) + 1
    print(f"LOSS frames={last_seen - got_last} rate={per_second:.0f} chunk={chunk}")
    assert last_seen - got_last <= 0.5 * per_second + chunk + 5


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage", "empty"])
def test_damaged_files_give_one_line_errors(recording, tmp_path, damage, capsys):
    path = str(tmp_path / f"{damage}.mcap")
    rng = np.random.default_rng(7)
    size = os.path.getsize(recording)
    if damage == "garbage":
        with open(path, "wb") as fh:
            fh.write(rng.bytes(5000))
    elif damage == "empty":
        open(path, "wb").close()
    else:
        shutil.copy(recording, path)
        with open(path, "r+b") as fh:
            if damage == "truncate":
                fh.truncate(int(rng.integers(size // 4, size - 100)))
            else:  # flip bytes inside chunks of the streams every command reads
                with open(recording, "rb") as src:
                    summary = make_reader(src).get_summary()
                flow = next(c.id for c in summary.channels.values()
                            if c.topic == "infant/r0/tracker/flow")
                chunks = [ci for ci in summary.chunk_indexes if flow in ci.message_index_offsets]
                for ci in chunks[:: max(1, len(chunks) // 5)]:
                    for _ in range(3):
                        fh.seek(ci.chunk_start_offset + 60 + int(rng.integers(
                            ci.compressed_size - 10)))
                        fh.write(bytes([int(rng.integers(256))]))
    cmds = [["info", path], ["babyhood", "fit", path, "-o", str(tmp_path / "m.npz")],
            ["diff", path, recording, "--streams", "tracker/flow"],
            ["replay", path, "--fast", "--connect", "tcp/127.0.0.1:1"]]
    for argv in cmds[:3]:
        code = cli.main(argv)
        err = capsys.readouterr().err.strip()
        assert code == 1, (argv, err)
        assert err and "Traceback" not in err and len(err.splitlines()) == 1, err
    if damage in ("garbage", "empty"):
        assert "not an MCAP file" in err
        assert cli.main(["recover", path, "-o", str(tmp_path / "r.mcap")]) == 1
    else:
        out = str(tmp_path / "r.mcap")
        assert cli.main(["recover", path, "-o", out]) == 0
        assert record.info(out)[0].problem is None
        # the run's metadata survives: the recovered file can be rerun from its flags
        with open(recording, "rb") as a, open(out, "rb") as b:
            runs = [{m.name: m.metadata for m in make_reader(fh).iter_metadata()}
                    for fh in (a, b)]
        assert runs[1]["roboinfant.run"] == runs[0]["roboinfant.run"]
        assert runs[1]["roboinfant.summary"]["recovered_from"] == os.path.abspath(path)


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("mount") is None,
                    reason="needs root to mount a small tmpfs")
def test_a_full_disk_stops_the_recording_by_name_and_keeps_what_was_flushed(tmp_path):
    disk = tmp_path / "disk"
    disk.mkdir()
    # room for a flush or two (half a second of frames at the loop's full rate is about 20 MB),
    # not for the run's 3000 frames (230 MB)
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", str(disk)], check=True)
    try:
        path = str(disk / "run.mcap")
        up = Up("--record", path, "--frames", "3000")
        with up:
            # the recording asked for failed: so did up
            assert up.proc.wait(timeout=180) == 1, "\n".join(up.lines[-40:])
        text = "\n".join(up.lines)
        assert "Traceback" not in text
        line = next(ln for ln in up.lines if "roboinfant record: cannot write" in ln)
        assert "No space left on device" in line and "`roboinfant recover" in line
        kept = int(line.split("at least ")[1].split()[0])
        assert "recorder refused its flags or files" in text and "restart 1/" not in text
        assert not [p for ps in up.pids().values() for p in ps if alive(p)]
        rec, stats = record.info(path)
        assert 0 < kept <= sum(s.count for s in stats.values())
        assert rec.problem  # it has no footer
    finally:
        subprocess.run(["umount", str(disk)], check=False)
    # nowhere to write at all: one line before anything is recorded
    r = subprocess.run(CLI + ["record", "-o", str(tmp_path / "no" / "dir.mcap"), "--connect",
                              "tcp/127.0.0.1:1"], capture_output=True, text=True, timeout=60)
    assert r.returncode in (1, 2) and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0


def test_the_black_box_writes_the_seconds_before_a_collision_frame_for_frame(
        tmp_path, youth_policy_file, sensorimotor_file):
    """`up youth --record box.mcap --snapshot 0.5 --snapshot-on collision`, with pursuit alone
    in control (`--arbiter-args "--priority pursuit"`: it drives into the obstacle in front of
    the ball): the first collision writes box.snapshot-0000.mcap, whole and indexed, holding
    every frame of the half second before it and the 2 s after (the default), and nothing else
    is written; `call recorder/snapshot` writes another on demand."""
    out = str(tmp_path / "box.mcap")
    with Up("youth", "--policy", youth_policy_file, "--model", sensorimotor_file,
            "--arbiter-args", "--priority pursuit", "--record", out, "--snapshot", "0.5",
            "--snapshot-on", "collision", "--duration", "600") as up:
        first = up.wait_line(r"recorder: snapshot: wrote (\S+) \(sim/event collision\)", 240)
        r = subprocess.run(CLI + ["call", "recorder/snapshot", "--connect", up.endpoint,
                                  "--json"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stdout + r.stderr
        asked = json.loads(r.stdout)["file"]
        assert up.stop() == 0
    path = first.group(1)
    assert path == str(tmp_path / "box.snapshot-0000.mcap") and not os.path.exists(out)
    assert asked == str(tmp_path / "box.snapshot-0001.mcap") and record.has_index(asked)
    rec = record.Recording(path)
    got = {st: [m for _, m in record.messages(path, [topics.key(st)], rec)]
           for st in ("camera/frame", "sim/event")}
    assert rec.problem is None and record.has_index(path)
    collision = next(m for m in got["sim/event"] if msgs.decode(m.data).kind == "collision")
    event = msgs.decode(collision.data)
    frames = [(m.log_time, msgs.decode(m.data).frame_seq) for m in got["camera/frame"]]
    seqs = [k for _, k in frames]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # frame for frame
    assert seqs[0] > 0 and event.frame_seq in seqs  # the run was longer than the window
    before = [t for t, _ in frames if t <= collision.log_time]
    assert 0.5e9 - 0.1e9 <= collision.log_time - before[0] <= 0.5e9  # half a second before
    assert 1.9e9 <= frames[-1][0] - collision.log_time  # and the two seconds after
    assert float(rec.metadata["roboinfant.snapshot"]["seconds_before"]) <= 0.5


def test_the_black_box_stays_within_its_megabytes_at_full_rate(recording, tmp_path):
    """`record --snapshot 60 --snapshot-mb 4` fed a whole recording as fast as the bus takes
    it (faster than the loop makes it): the ring never holds more than 4 MB, so the snapshot
    asked for at the end holds the last frames that fit, each once and in order."""
    out = str(tmp_path / "ring.mcap")
    with _watched_bus() as (endpoint, watch), _recorder(
            endpoint, watch, "-o", out, "--snapshot", "60", "--snapshot-mb", "4") as p:
        r = subprocess.run(CLI + ["replay", recording, "--fast", "--streams", "camera/frame",
                                  "--connect", endpoint], capture_output=True, text=True,
                           timeout=120)
        assert r.returncode == 0, r.stderr
        asked = subprocess.run(  # written in its turn: after every frame taken in
            CLI + ["call", "recorder/snapshot", "--connect", endpoint, "--json"],
            capture_output=True, text=True, timeout=60)
        assert asked.returncode == 0, asked.stdout
        snap = json.loads(asked.stdout)
        text = _stopped(p)
    assert p.returncode == 0, text
    peak = float(re.search(r"at most ([\d.]+) of 4 MB", text).group(1))
    assert 3.0 < peak <= 4.0, text
    frames = [m for _, m in record.messages(snap["file"], [topics.key("camera/frame")])]
    assert sum(len(m.data) for m in frames) <= 4e6 and len(frames) >= 40
    seqs = [msgs.decode(m.data).frame_seq for m in frames]
    assert seqs == list(range(FRAMES - len(seqs), FRAMES))  # the last ones, each once


def test_a_replay_steered_from_a_terminal_and_over_the_bus(recording):
    """`replay --paused --step-stream camera/frame` under a pseudo-terminal on a real bus: paused
    it publishes nothing; → publishes exactly one frame; `call replay/seek` lands on the first
    frame at or after its time; [ seeks back 5 s (to the start); + doubles the rate and the
    status line says so; space plays; `call replay/pause` stops it; Ctrl-C ends it and gives
    the terminal back."""
    import pty
    router = bus.open_session(bus.BusConfig(mode="router", listen=(endpoint := free_endpoint(),)))
    watcher = bus.open_session(bus.BusConfig(connect=(endpoint,)))
    col = Collector(watcher, ["camera/frame"])
    key = topics.key("camera/frame")
    times = [m.log_time for _, m in record.messages(recording, [key, topics.key("motor/wheels")])]
    frames = [(m.log_time, msgs.decode(m.data).frame_seq)
              for _, m in record.messages(recording, [key])]
    master, slave = pty.openpty()
    p = subprocess.Popen(CLI + ["replay", recording, "--paused", "--step-stream", "camera/frame",
                                "--streams", "camera/frame", "motor/wheels", "--connect",
                                endpoint], stdin=slave, stdout=slave, stderr=slave)
    os.close(slave)
    screen: list[bytes] = []

    def read() -> None:
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:
                return
            if not data:
                return
            screen.append(data)
    reader = threading.Thread(target=read, daemon=True)
    reader.start()

    def shown(text: str, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while text not in b"".join(screen).decode(errors="replace"):
            assert time.monotonic() < deadline and p.poll() is None, (
                f"never showed {text!r}: {b''.join(screen)[-400:]!r}")
            time.sleep(0.02)

    def call(name: str, request: str = "{}", ok: bool = True) -> dict:
        r = subprocess.run(CLI + ["call", name, request, "--connect", endpoint, "--json"],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == (0 if ok else 1), r.stdout + r.stderr
        return json.loads(r.stdout)

    def seqs() -> list[int]:
        return [f.frame_seq for f in col.snapshot("camera/frame")]
    try:
        shown("rate 1x  paused")
        time.sleep(1.0)  # paused: nothing goes out (no readiness signal for "nothing")
        assert seqs() == []
        os.write(master, b"\x1b[C")  # →: one frame
        col.wait(lambda m: len(m["camera/frame"]) >= 1, timeout=30)
        time.sleep(0.5)
        assert seqs() == [frames[0][1]]
        reply = call("replay/seek", '{"seconds": 2.0}')
        assert reply["ok"] and reply["time"] == 2.0 and reply["paused"]
        os.write(master, b"\x1b[C")
        col.wait(lambda m: len(m["camera/frame"]) >= 2, timeout=30)
        first_after = next(k for t, k in frames if (t - times[0]) / 1e9 >= 2.0)
        assert seqs()[1] == first_after  # within one message of the time asked for
        os.write(master, b"[")  # back 5 s: to the start
        os.write(master, b"\x1b[C")
        col.wait(lambda m: len(m["camera/frame"]) >= 3, timeout=30)
        assert seqs()[2] == frames[0][1]
        os.write(master, b"+")
        shown("rate 2x  paused")
        assert call("replay/rate", '{"rate": 4}')["rate"] == 4.0
        os.write(master, b" ")  # play
        shown("rate 4x  playing")
        col.wait(lambda m: len(m["camera/frame"]) >= 50, timeout=60)
        assert call("replay/pause")["paused"]
        n = len(seqs())
        time.sleep(0.5)
        assert len(seqs()) <= n + 1  # at most the one in flight
        assert call("replay/pause", ok=False)["error"] == "already paused"
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=30) == 0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        os.close(master)
        reader.join(timeout=5)
        col.close()
        watcher.close()
        router.close()
    assert b"replayed " in b"".join(screen)

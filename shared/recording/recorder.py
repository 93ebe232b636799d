"""The recorder process: subscribes to the robot's streams and writes them to MCAP.

`roboinfant record` and `roboinfant up --record FILE` run it. It flushes a chunk every
``flush_every`` seconds, so a recorder killed with SIGKILL loses at most about that much, and
what it has received but not yet written: it warns when that backlog exceeds a flush period.
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import json
import os
import platform
import queue
import socket
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from roboinfant.messages import msgs, topics
from roboinfant.recording.black_box import BlackBox
from roboinfant.recording.record import RecordingWriter, stream_key
from roboinfant.recording.split_writer import SplitWriter, set_directory
from roboinfant.runtime import bus, config, user_services
from roboinfant.runtime.config import doc
from roboinfant.runtime.service import EXIT_CONFIG
from roboinfant.runtime.signals import StopSignals


@dataclass
class RecorderConfig:
    """Recorder settings."""

    output: str = doc("MCAP file to write", "run.mcap")
    streams: tuple[str, ...] = doc("streams or key expressions to record", ("**",))
    flush_every: float = doc("seconds between chunk flushes (the most a crash can lose)", 0.5)
    compression: str = doc("chunk compression: zstd (the default: the smallest files at the "
                           "loop's full output), lz4 or none", "zstd")
    overwrite: bool = doc("replace an existing output file (default: write NAME.1.mcap, ...)",
                          False)
    max_size: float = doc("split into parts of about this many MB (a directory NAME/ of "
                          "NAME_0000.mcap, ...; 0: one file)", 0.0)
    max_duration: float = doc("split into parts of this many seconds (0: one file)", 0.0)
    start_paused: bool = doc("start paused: nothing is written until `roboinfant call "
                             "recorder/resume`", False)
    snapshot: float = doc("the black box: keep only the last S seconds in memory and write "
                          "them as a file of their own on `call recorder/snapshot` or "
                          "--snapshot-on (0: record everything)", 0.0)
    snapshot_mb: float = doc("the black box's memory bound: at most this many MB of messages "
                             "(the oldest go first)", 256.0)
    snapshot_on: tuple[str, ...] = doc("world events (sim/event kinds) that write a snapshot: "
                                       "collision, contact, ...", ())
    snapshot_after: float = doc("seconds after the event a snapshot also keeps", 2.0)
    graph: str = doc("graph name for the run metadata", "")
    seed: int = doc("seed for the run metadata", -1)
    run: str = doc("JSON for the run metadata: the launcher's command line and every "
                   "service's (enough to rerun it)", "")

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not 0.01 <= self.flush_every <= 10:
            raise ValueError("--flush-every must be in 0.01..10 s")
        if self.compression not in ("zstd", "lz4", "none"):
            raise ValueError(f"--compression {self.compression!r}: choose zstd, lz4 or none")
        if not (0 <= self.max_size <= 1e6 and 0 <= self.max_duration <= 1e6):
            raise ValueError("--max-size (MB) and --max-duration (s) must be in 0..1e6 "
                             "(0: no split)")
        if 0 < self.max_size < 0.1 or 0 < self.max_duration < 1:
            raise ValueError("--max-size is at least 0.1 MB and --max-duration at least 1 s "
                             "(a part per flush would be all index)")
        if not 0 <= self.snapshot <= 3600 or not 1 <= self.snapshot_mb <= 65536 \
                or not 0 <= self.snapshot_after <= 600:
            raise ValueError("--snapshot must be in 0..3600 s, --snapshot-mb in 1..65536 and "
                             "--snapshot-after in 0..600 s")
        if (self.snapshot_on or self.snapshot_after != 2.0
                or self.snapshot_mb != 256.0) and not self.snapshot:
            raise ValueError("--snapshot-on, --snapshot-after and --snapshot-mb: only with "
                             "--snapshot S")
        kinds = set(msgs.specs(msgs.SimEvent)["kind"].choices or ())
        bad = sorted(set(self.snapshot_on) - kinds)
        if bad:
            raise ValueError(f"--snapshot-on {' '.join(bad)}: not a world event (choose from "
                             f"{', '.join(sorted(kinds))})")
        if self.snapshot and (self.max_size or self.max_duration or self.start_paused):
            raise ValueError("--snapshot keeps a black box in memory: not with --max-size, "
                             "--max-duration or --start-paused")
        parent = os.path.dirname(os.path.abspath(self.output))
        if not os.path.isdir(parent):
            raise ValueError(f"cannot write {self.output}: no directory {parent}")


def free_path(path: str) -> str:
    """``path`` if it does not exist, else the first free ``stem.N.ext`` (nothing is clobbered)."""
    if not os.path.exists(path):
        return path
    stem, ext = os.path.splitext(path)
    n = 1
    while os.path.exists(f"{stem}.{n}{ext}"):
        n += 1
    return f"{stem}.{n}{ext}"


def open_writer(cfg: RecorderConfig, metadata: dict[str, str], log
                ) -> tuple[str, RecordingWriter | SplitWriter | BlackBox]:
    """The output (a free name unless ``--overwrite``) and its writer: one file, or with
    ``--max-size``/``--max-duration`` a directory of parts, or with ``--snapshot`` the black
    box; OSError when it cannot be made."""
    if cfg.snapshot:
        box = BlackBox(cfg.output, cfg.snapshot, int(cfg.snapshot_mb * 1e6), metadata,
                       tuple(cfg.snapshot_on), cfg.snapshot_after, cfg.compression,
                       event_key=stream_key("sim/event", metadata.get("robot",
                                                                      topics.DEFAULT_ROBOT)),
                       said=lambda path, why: log.info("snapshot: wrote %s (%s)", path, why))
        log.info("black box: the last %g s in memory, at most %g MB; a snapshot on `call "
                 "recorder/snapshot`%s", cfg.snapshot, cfg.snapshot_mb,
                 f" and on sim/event {', '.join(cfg.snapshot_on)} (with {cfg.snapshot_after:g} "
                 "s after)" if cfg.snapshot_on else "")
        return cfg.output, box
    if not (cfg.max_size or cfg.max_duration):
        out = cfg.output if cfg.overwrite else free_path(cfg.output)
        if out != cfg.output:
            log.warning("%s exists; recording to %s", cfg.output, out)
        return out, RecordingWriter(out, metadata, cfg.compression)
    folder, stem = set_directory(cfg.output)
    if cfg.overwrite:
        for old in glob.glob(os.path.join(folder, f"{glob.escape(stem)}_*.mcap")):
            os.unlink(old)
    elif os.path.exists(folder):
        free = free_path(folder)
        log.warning("%s exists; recording to %s", folder, free)
        folder = free
    return folder, SplitWriter(folder, stem, metadata, cfg.compression,
                               int(cfg.max_size * 1e6), cfg.max_duration)


def versions() -> dict[str, str]:
    """Versions of the packages a run depends on."""
    from importlib.metadata import PackageNotFoundError, version
    out = {"python": platform.python_version()}
    for pkg in ("roboinfant", "eclipse-zenoh", "numpy", "opencv-python-headless", "mcap",
                "msgpack", "msgspec", "numba"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "absent"
    return out


def run_metadata(cfg: RecorderConfig, robot: str) -> dict[str, str]:
    """The run metadata record: graph, seed, versions, environment."""
    return {"graph": cfg.graph, "seed": str(cfg.seed), "robot": robot,
            "streams": json.dumps(list(cfg.streams)), "versions": json.dumps(versions()),
            "host": socket.gethostname(), "platform": platform.platform(),
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "argv": json.dumps(sys.argv), "run": cfg.run}


class Pause:
    """The recording's pause and resume (recorder/pause, recorder/resume, ``--start-paused``):
    while paused the messages that come are counted, not written; each change is a
    RecorderEvent written into the file where it happened, and a resume starts the streams'
    sequence checks afresh (the gap is no loss)."""

    def __init__(self, inbox: queue.SimpleQueue, key: str, writer, paused: bool = False,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.inbox, self.key, self.writer, self.clock = inbox, key, writer, clock
        self.paused, self.since, self.dropped, self.seq = False, 0.0, 0, 0
        self.dropped_all = 0  # over every pause
        self.lock = threading.Lock()
        self.t0 = clock()
        if paused:
            self.pause()

    def drop(self) -> bool:
        """Whether a message that comes now is left out (paused: counted)."""
        if self.paused:
            with self.lock:
                if self.paused:
                    self.dropped += 1
                    self.dropped_all += 1
                    return True
        return False

    def _event(self, kind: str, paused_s: float = 0.0, dropped: int = 0) -> None:
        ev = msgs.RecorderEvent(t=self.clock() - self.t0, seq=0, frame_seq=-1, kind=kind,
                                paused_s=paused_s, dropped=dropped)
        self.inbox.put((self.key, msgs.encode(ev, seq=self.seq), time.time_ns()))
        self.seq += 1

    def pause(self) -> msgs.RecorderReply:
        """recorder/pause: stop writing (not ok if paused already)."""
        with self.lock:
            if self.paused:
                return self._reply(False, "already paused")
            self._event("pause")
            self.paused, self.since, self.dropped = True, self.clock(), 0
            return self._reply(True)

    def resume(self) -> msgs.RecorderReply:
        """recorder/resume: write again (not ok if not paused)."""
        with self.lock:
            if not self.paused:
                return self._reply(False, "not paused")
            self.inbox.put(self.writer.seqs.forget)  # in order: before what comes next
            self._event("resume", self.clock() - self.since, self.dropped)
            self.paused = False
            return self._reply(True)

    def _reply(self, ok: bool, error: str = "") -> msgs.RecorderReply:
        return msgs.RecorderReply(t=self.clock() - self.t0, seq=0, frame_seq=-1, ok=ok,
                                  paused=self.paused, messages=self.writer.count, error=error)

    def answer(self, ask: Callable[[], msgs.RecorderReply]) -> Callable[[bytes], bytes]:
        """A queryable's handler: any request (or none) is the asking."""
        def handle(payload: bytes) -> bytes:
            if payload:
                msgs.decode(payload, msgs.RecorderRequest)  # a malformed one: an error reply
            return msgs.encode(ask())
        return handle


def snapshot(inbox: queue.SimpleQueue, writer, pause: Pause,
             timeout: float = 60.0) -> msgs.RecorderReply:
    """recorder/snapshot: the black box's ring written as a file of its own, by the writer
    thread in its turn (not ok without ``--snapshot``, or when the write fails)."""
    if not isinstance(writer, BlackBox):
        return pause._reply(False, "not a black box: start the recorder with --snapshot S")
    done: queue.SimpleQueue = queue.SimpleQueue()

    def write() -> None:
        try:
            done.put(writer.snapshot())
        except OSError as exc:
            done.put(exc)
    inbox.put(write)
    try:
        got = done.get(timeout=timeout)
    except queue.Empty:
        return pause._reply(False, f"the snapshot was not written within {timeout:g} s")
    if isinstance(got, OSError):
        return pause._reply(False, f"cannot write the snapshot: {got.strerror or got}")
    reply = pause._reply(True)
    return dataclasses.replace(reply, file=got)


def drain(inbox: queue.SimpleQueue, writer, flush_every: float,
          clock: Callable[[], float] = time.monotonic) -> OSError | None:
    """Write what comes into ``inbox`` ((key, data, log time) items; a callable is called in
    its turn; None ends it) and flush a chunk at least every ``flush_every`` s of ``clock``,
    also while nothing comes: the most a killed recorder loses. Returns the write's error that
    stopped it, or None."""
    next_flush = clock() + flush_every
    while True:
        try:
            item = inbox.get(timeout=max(0.0, next_flush - clock()))
        except queue.Empty:
            item = ()
        if item is None:
            return None
        try:
            if callable(item):
                item()
            elif item:
                writer.write(*item)
            if clock() >= next_flush:
                writer.flush()
                next_flush = clock() + flush_every
        except OSError as exc:
            return exc


def watch_backlog(stop: threading.Event, backlog: Callable[[], int], flush_every: float,
                  log) -> None:
    """Until ``stop``: warn (at most every 10 s) when the writer's backlog (messages received,
    not yet written) grew over a flush period: the disk or CPU is slower than the bus, and a kill
    would lose that backlog on top of the flush period."""
    before, warned = backlog(), -1e9
    while not stop.wait(flush_every):
        now, behind = time.monotonic(), backlog()
        if behind > before > 0 and now - warned > 10:
            log.warning("the writer is %d messages behind what came in (the disk or the CPU is "
                        "slower than the bus); a kill now would lose them", behind)
            warned = now
        before = behind


def main(argv: list[str] | None = None) -> int:
    """Run the recorder until SIGINT/SIGTERM; finish the file; print the loss summary."""
    p = argparse.ArgumentParser(prog="roboinfant record", description=RecorderConfig.__doc__)
    config.add_arguments(p, RecorderConfig)
    p.add_argument("-o", dest="output", default=None, help="MCAP file to write")
    bus.add_bus_arguments(p)
    args = p.parse_args(argv)
    bus.setup_logging("recorder")
    try:
        user_services.add_from_env()  # a graph's added services: their streams' schemas
        cfg = config.from_args(RecorderConfig, args)
        bus_cfg = bus.bus_config_from_args(args, identity="recorder")
    except ValueError as exc:
        print(f"roboinfant record: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    node = bus.Node("recorder", bus_cfg)
    stop = threading.Event()

    def _on_signal(signum: int) -> None:
        node.log.info("signal %d: draining and finishing the file", signum)
        stop.set()
    stop_signals = StopSignals(_on_signal).start()
    node.log.info("config %s", config.describe(cfg))
    try:
        out, writer = open_writer(cfg, run_metadata(cfg, bus_cfg.robot), node.log)
    except OSError as exc:
        stop_signals.close()
        print(f"roboinfant record: cannot write {cfg.output}: {exc.strerror or exc}",
              file=sys.stderr)
        return EXIT_CONFIG
    inbox: queue.SimpleQueue = queue.SimpleQueue()
    pause = Pause(inbox, stream_key("recorder/event", bus_cfg.robot), writer, cfg.start_paused)
    last_rx = [time.monotonic()]
    failed: list[OSError] = []  # the write that failed (a full disk), if one did

    def write_loop() -> None:
        """The only thread touching the file: the zenoh callbacks never wait for disk or zstd.
        A write that fails stops the recording (and the recorder): what was flushed stays."""
        error = drain(inbox, writer, cfg.flush_every)
        if error is not None:
            failed.append(error)
            stop.set()

    thread = threading.Thread(target=write_loop, name="writer")
    thread.start()
    try:
        with node:
            def on_sample(key: str, data: bytes) -> None:
                last_rx[0] = time.monotonic()
                node.received[topics.stream_of(key, node.robot) or key] += 1
                if not pause.drop():
                    inbox.put((key, data, time.time_ns()))

            for pattern in cfg.streams:
                node.subscribe_raw(stream_key(pattern, bus_cfg.robot), on_sample)
            node.queryable("recorder/pause", pause.answer(pause.pause))
            node.queryable("recorder/resume", pause.answer(pause.resume))
            node.queryable("recorder/snapshot", pause.answer(lambda: snapshot(
                inbox, writer, pause)))
            node.announce()
            if cfg.start_paused:
                node.log.info("paused from the start: `roboinfant call recorder/resume` "
                              "starts writing")
            watch_backlog(stop, lambda: sum(node.received.values()) - pause.dropped_all
                          - (writer.count - pause.seq), cfg.flush_every, node.log)
            # drain what is still on its way: until the bus is quiet for a moment (at most 2 s)
            deadline = time.monotonic() + 2.0
            while time.monotonic() < deadline and time.monotonic() - last_rx[0] < 0.2:
                stop.wait(0.02)
    except ConnectionError as exc:
        print(f"roboinfant record: {exc}", file=sys.stderr)
        return 1
    finally:
        inbox.put(None)
        thread.join()
        lost = sum(writer.seqs.lost.values())
        restarts = sum(writer.seqs.restarts.values())
        if not failed:
            try:
                writer.close({"messages": str(writer.count), "lost": str(lost),
                              "restarts": str(restarts), "pauses": str((pause.seq + 1) // 2),
                              "left_out_while_paused": str(pause.dropped_all),
                              "lost_by_stream": json.dumps(writer.seqs.lost)})
            except OSError as exc:  # the disk filled up while finishing
                failed.append(exc)
        if failed:
            writer.abandon()
        stop_signals.close()
    if failed:
        print(f"roboinfant record: cannot write {out}: {failed[0].strerror or failed[0]}; "
              f"recording stopped; at least {writer.flushed} messages are in the file (`roboinfant "
              f"recover {out} -o WHOLE.mcap` makes it whole)", file=sys.stderr, flush=True)
        return EXIT_CONFIG
    if isinstance(writer, BlackBox):
        print(f"black box: kept the last {cfg.snapshot:g} s of {writer.count} messages on "
              f"{len(writer.seqs.last)} streams in memory (at most {writer.peak / 1e6:.1f} of "
              f"{cfg.snapshot_mb:g} MB); wrote {len(writer.files)} snapshot"
              f"{'s' if len(writer.files) != 1 else ''}"
              + (f": {', '.join(writer.files)}" if writer.files else "")
              + f"; lost {lost} (sequence gaps)", flush=True)
        return 0
    where = out if not isinstance(writer, SplitWriter) else f"{out} ({len(writer.files)} parts)"
    n = (pause.seq + 1) // 2
    paused = (f"; {n} pause{'s' if n != 1 else ''}, {pause.dropped_all} messages left out "
              "meanwhile") if pause.seq else ""
    print(f"recorded {writer.count} messages on {len(writer.seqs.last)} streams to "
          f"{where}; lost {lost} (sequence gaps), {restarts} publisher restarts{paused}",
          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

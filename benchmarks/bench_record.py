"""record-rate, record-mbps and fit-indexed.

record-rate: the highest message rate (frames included, the babyhood mix of six messages per
step) at which the recorder process keeps every message, against the rate the lockstep loop
produces (ratio >= 1: the recorder keeps up).

record-mbps: the highest rate in MB/s of that mix (every frame a different, incompressible
image) that the recorder process keeps without loss over the bus, against the mcap library's
plain writer (its defaults: zstd chunks) writing the same bytes to a file, no bus; once for each
of the recorder's compressions (`record-mbps` is the default's, zstd; then `record-mbps-lz4` and
`record-mbps-none`). The mix is offered by a peer process's session on one router, as `up`'s
services offer theirs to the recorder (a peer too), its large messages from a shared-memory pool
as theirs are; `record-mbps-no-shm` offers the same with shared memory off on both sides
(``--no-shm``), interleaved with the default's repeats.

fit-indexed: `babyhood fit`'s reading of its streams through the MCAP index against the mcap
library's own indexed read of the same streams (`iter_messages(topics=...)`) of the same file
(>= 100,000 messages), each message's fields that fit reads decoded and checked on both sides,
interleaved in the same run; the library's read decoding each message whole, and a full
scan's time, are printed beside them.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
import zenoh
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

from benchmarks.bench_loop import over_bus
from benchmarks.common import REPEATS, report
from roboinfant.lab import offline
from roboinfant.messages import msgs, topics
from roboinfant.recording import record
from roboinfant.runtime import bus, liveliness, shm
from tests.integration.harness import free_endpoint


def step_messages(k: int, image: np.ndarray) -> list[tuple[str, bytes]]:
    """The six messages of one babyhood step, frame k."""
    z7 = np.zeros((7, 7), np.int32)
    return [
        ("camera/frame", msgs.encode(msgs.Frame(t=k / 30, seq=k, frame_seq=k, episode=0,
                                                image=image))),
        ("sim/truth", msgs.encode(msgs.SimTruth(
            t=k / 30, seq=k, frame_seq=k, episode=0, pose=np.zeros(3),
            velocity=np.array([0.1, 0.2]) * ((k // 8) % 5), wheels=np.zeros(2), env="empty",
            target=np.zeros(0), target_box=np.zeros(0, np.float32), obstacles=np.zeros((0, 4)),
            obstacle_boxes=np.zeros((0, 4), np.float32), collisions=0))),
        ("tracker/flow", msgs.encode(msgs.FlowField(
            t=k / 30, seq=k, frame_seq=k, vectors=np.full((7, 7, 2), (k // 8) % 5, np.float32),
            sad=z7, valid=np.ones((7, 7), bool), centers=np.zeros((7, 7, 2), np.float32)))),
        ("behavior/babble", msgs.encode(msgs.BehaviorProposal(
            t=k / 30, seq=k, frame_seq=k, behavior="babble", action=(k // 8) % 25,
            values=np.zeros(25, np.float32), active=True))),
        ("arbiter/action", msgs.encode(msgs.Action(t=k / 30, seq=k, frame_seq=k,
                                                   action=(k // 8) % 25, source="babble"))),
        ("motor/wheels", msgs.encode(msgs.WheelCommand(
            t=k / 30, seq=k, frame_seq=k, action=(k // 8) % 25, omega_r=1.0, omega_l=1.0,
            reason="action"))),
    ]


def image_pool(n: int = 256) -> list[np.ndarray]:
    """``n`` different camera-size random images (incompressible; cycled, far apart enough
    that no zstd chunk holds one twice)."""
    rng = np.random.default_rng(2)
    return [rng.integers(0, 256, (240, 320), dtype=np.uint8) for _ in range(n)]


def step_mix(images: list[np.ndarray]) -> list[list[tuple[str, bytes]]]:
    """The six messages of one step for each image, encoded once: offering them again is only
    the puts, so the offered rate is not held down by this process's encoding."""
    return [step_messages(k, image) for k, image in enumerate(images)]


def keeps_up(steps_per_s: float, seconds: float, tmp: str,
             mix: list[list[tuple[str, bytes]]] | None = None,
             compression: str = "zstd", transport: str = "shm") -> tuple[bool, float, float]:
    """Publish the mix at a rate to a recorder process (one step's messages encoded per step
    with one image, or ``mix``'s steps in turn), both zenoh peers on one router, the large
    messages from a shared-memory pool (``transport`` shm) or not (net: --no-shm on both);
    (no loss, messages per second offered, MB per second written: the bytes over the time from
    the first message to the recorder's exit with everything on disk)."""
    ep = free_endpoint()
    path = os.path.join(tmp, f"rate{int(steps_per_s)}.mcap")
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    shared = transport == "shm"
    rec = subprocess.Popen([sys.executable, "-m", "roboinfant.recording.recorder", "-o", path,
                            "--overwrite", "--compression", compression, "--connect", ep,
                            "--zenoh-mode", "peer", *([] if shared else ["--no-shm"])],
                           stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    offer = bus.open_session(bus.BusConfig(mode="peer", connect=(ep,), shared_memory=shared))
    pool = shm.SharedPool() if shared else None
    try:
        live = liveliness.Liveliness(router, topics.DEFAULT_ROBOT)
        missing = live.wait(["recorder"], 60)
        live.close()
        if missing:
            raise RuntimeError("recorder did not come up")
        image = np.random.default_rng(0).integers(0, 256, (240, 320), np.uint8)
        nbytes = 0
        block = zenoh.CongestionControl.BLOCK  # as the services publish data streams
        pubs = {s: offer.declare_publisher(topics.key(s), congestion_control=block) for s in
                ("camera/frame", "sim/truth", "tracker/flow", "behavior/babble",
                 "arbiter/action", "motor/wheels")}
        n_steps = int(steps_per_s * seconds)
        t0 = time.perf_counter()
        for k in range(n_steps):
            delay = t0 + k / steps_per_s - time.perf_counter()
            if delay > 0:
                time.sleep(delay)  # pacing the offered rate (not waiting for readiness)
            for stream, data in (mix[k % len(mix)] if mix else step_messages(k, image)):
                pubs[stream].put(data if pool is None else pool.payload(data))
                nbytes += len(data)
        elapsed = time.perf_counter() - t0
        bus.drain(offer)  # all of it routed: then the recorder drains until the bus is quiet
        rec.send_signal(signal.SIGTERM)
        rec.wait(timeout=60)
        written = time.perf_counter() - t0
        for p in pubs.values():
            p.undeclare()
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.wait()
        offer.close()
        router.close()
    _, stats = record.info(path)
    got = sum(stats[topics.key(s)].count for s in pubs if topics.key(s) in stats)
    os.unlink(path)
    return got == 6 * n_steps, 6 * n_steps / elapsed, nbytes / written / 1e6


def plain_writer_mbps(mix: list[list[tuple[str, bytes]]], steps: int = 2000) -> float:
    """MB/s of the mcap library's Writer (its defaults) writing the same mix to a file."""
    from mcap.writer import Writer
    with tempfile.TemporaryDirectory() as tmp, open(os.path.join(tmp, "plain.mcap"), "wb") as fh:
        w = Writer(fh)
        w.start()
        schema = w.register_schema("roboinfant", "jsonschema", b"{}")
        channels = {s: w.register_channel(topics.key(s), "msgpack", schema) for s, _ in mix[0]}
        nbytes, t0 = 0, time.perf_counter()
        for k in range(steps):
            for stream, data in mix[k % len(mix)]:
                w.add_message(channels[stream], log_time=k, data=data, publish_time=k)
                nbytes += len(data)
        w.finish()
        fh.flush()
        os.fsync(fh.fileno())
        return nbytes / (time.perf_counter() - t0) / 1e6


def record_mbps(compression: str = "zstd") -> None:
    """The recorder's highest lossless MB/s with ``compression`` (the line's name says which
    but for the default) against the plain mcap writer."""
    name = "record-mbps" if compression == "zstd" else f"record-mbps-{compression}"
    mix = step_mix(image_pool())
    baseline = plain_writer_mbps(mix)
    best, top = 0.0, 300
    with tempfile.TemporaryDirectory() as tmp:
        for steps in (300, 600, 900, 1200, 1600, 2000, 2500, 3000, 4000, 6000, 8000):
            ok, rate, mbps = keeps_up(steps, 4.0, tmp, mix, compression)
            short = rate < 0.95 * 6 * steps  # the offering process's own limit, not the recorder's
            print(f"{name}: {steps} steps/s asked, {rate / 6:.0f} offered -> {mbps:.0f} MB/s "
                  f"written, {'no loss' if ok else 'LOSS'}"
                  + (" (the offer's own limit: the recorder's is higher)" if short else ""),
                  flush=True)
            if not ok:
                break
            if mbps > best:
                best, top = mbps, steps
            if short:
                break
        # then the highest lossless rate again, beside the plain writer, repeat by repeat (and,
        # for the default compression, without shared memory too)
        net = compression == "zstd"
        ours, ours_net, plain = [], [], []
        for _ in range(REPEATS):
            ok, _, mbps = keeps_up(top, 4.0, tmp, mix, compression)
            ours.append(mbps if ok else 0.0)
            if net:
                ok, _, mbps = keeps_up(top, 4.0, tmp, mix, compression, "net")
                ours_net.append(mbps if ok else 0.0)
            plain.append(plain_writer_mbps(mix))
    print(f"{name}: the search's best {best:.0f} MB/s at {top} steps/s; the plain mcap "
          f"writer {baseline:.0f} MB/s before it", flush=True)
    report(name, ours, plain, "MB/s", higher_is_better=True)
    if net:
        report(f"{name}-no-shm", ours_net, plain, "MB/s", higher_is_better=True)


def record_rate() -> None:
    loop = over_bus(4.0) * 6  # messages per second the lockstep loop produces
    best = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for steps in (100, 150, 200, 250, 300, 400, 600, 900, 1200, 1600):
            ok, rate, _ = keeps_up(steps, 3.0, tmp)
            print(f"record-rate: {rate:.0f} msg/s offered -> {'no loss' if ok else 'LOSS'}",
                  flush=True)
            if not ok:
                break
            best = rate
            if best >= 1.5 * loop:  # past what the loop makes, with room: enough shown
                break
    # a capacity, not a speedup: the search stops once past 1.5x what the loop makes
    print(f"CAPACITY name=record-rate at_least={best:.0f} unit=msg/s loop_makes={loop:.0f} "
          f"enough={int(best >= loop)}", flush=True)


def library_indexed_pairs(path: str, whole: bool = False) -> int:
    """The comparison: the mcap library's own indexed read of the three streams
    (``make_reader(...).iter_messages(topics=...)``, through the summary's chunk index), each
    message's fields that ``babyhood fit`` reads decoded and checked (``msgs.decode_fields``,
    the same fields fit decodes); ``whole``: every message decoded whole (``msgs.decode``).
    (Not ``record.scan``: that is ours.)"""
    from mcap.reader import make_reader
    fields = {topics.key(s): v for s, v in offline.FIT_FIELDS.items()}
    n = 0
    with open(path, "rb") as fh:
        for _schema, channel, message in make_reader(fh).iter_messages(topics=list(fields)):
            if whole:
                msgs.decode(message.data)
            else:
                msgs.decode_fields(message.data, *fields[channel.topic])
            n += 1
    return n


def full_scan_pairs(path: str):
    """The mcap library's reader through every record of the file (CRCs checked), keeping and
    decoding the three streams: what reading without an index costs (printed, not the line)."""
    keys = {topics.key("tracker/flow"), topics.key("motor/wheels"), topics.key("sim/truth")}
    channels: dict[int, str] = {}
    n = 0
    with open(path, "rb") as fh:
        for rec in StreamReader(fh, validate_crcs=True, record_size_limit=1 << 30).records:
            if isinstance(rec, Channel):
                channels[rec.id] = rec.topic
            elif isinstance(rec, Message) and channels.get(rec.channel_id) in keys:
                msgs.decode(rec.data)
                n += 1
    return n


def fit_indexed(n_messages: int = 102_000) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "big.mcap")
        w = record.RecordingWriter(path)
        rng = np.random.default_rng(1)
        steps = n_messages // 6
        for k in range(steps):
            image = rng.integers(0, 256, (240, 320), dtype=np.uint8)  # camera-size, incompressible
            for stream, data in step_messages(k, image):
                w.write(topics.key(stream), data, k * 33_333_333)
            if k % 135 == 134:  # the recorder flushes every 0.5 s; lockstep makes ~270 steps/s
                w.flush()
        w.close()
        t_index, t_lib = [], []
        for _ in range(REPEATS):  # ours and the library's indexed read, alternating
            t0 = time.perf_counter()
            pairs, *_ = offline.read_pairs(path)
            t_index.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            library_indexed_pairs(path)
            t_lib.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        full_scan_pairs(path)
        t_scan = time.perf_counter() - t0
        t0 = time.perf_counter()
        library_indexed_pairs(path, whole=True)
        t_whole = time.perf_counter() - t0
        print(f"fit-indexed: {6 * steps} messages, {os.path.getsize(path) / 1e6:.0f} MB, "
              f"{len(pairs.actions)} pairs; the library's indexed read decoding each message "
              f"whole {t_whole:.2f} s; a full scan without the index {t_scan:.2f} s",
              flush=True)
    report("fit-indexed", t_index, t_lib, "s", higher_is_better=False)


def main() -> int:
    fit_indexed()
    record_rate()
    for compression in ("zstd", "lz4", "none"):
        record_mbps(compression)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""soak (`make soak`, not part of `make test`): realtime childhood with recording for a long
while, then what went wrong, if anything.

``python -m benchmarks.soak [--minutes 10] [--policy pursuit.npz] [--keep DIR]``

It trains a pursuit policy unless given one, runs ``up childhood --policy … --clock realtime
--record …`` for the minutes asked, and reports:
- lost messages: sequence gaps in the recording, per stream, and the recorder's own count;
- each service's RSS a minute in and at the end (growth, %);
- the 99th-percentile frame-to-wheel latency: for each ``frame_seq``, the recorder's arrival
  time of ``motor/wheels`` minus that of ``camera/frame`` (one clock, the recorder's);
- the messages each service rejected (its last recorded health: foreign, malformed, repeated);
- restarts: pids the launcher started beyond one per service.
It ends with one line, ``SOAK minutes=… lost=… rss_growth_max_pct=… p99_frame_to_wheel_ms=…
rejected=… restarts=… ok=…`` (targets: 0 lost, growth < 5 %, 0 restarts), and exits 1 if a
target is missed.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import msgpack
import numpy as np

from roboinfant.messages import msgs
from roboinfant.recording import record
from tests.integration.harness import Up

CLI = [sys.executable, "-m", "roboinfant.cli"]
SERVICES = ("world_sim", "tracker", "learner", "arbiter", "motor", "recorder")


def rss_kb(pid: int) -> int | None:
    """Resident set size of a live process, kB (None if it is gone)."""
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def latencies_ms(path: str) -> np.ndarray:
    """Frame-to-wheel latency of every frame_seq answered, ms (recorder arrival times)."""
    frames: dict[int, int] = {}
    wheels: dict[int, int] = {}
    keys = {record.stream_key("camera/frame"): frames, record.stream_key("motor/wheels"): wheels}
    for ch, m in record.messages(path, list(keys), ordered=False):
        seq = msgpack.unpackb(m.data, raw=False).get("frame_seq", -1)
        keys[ch.topic].setdefault(seq, m.log_time)
    both = sorted(set(frames) & set(wheels))
    return np.array([(wheels[k] - frames[k]) / 1e6 for k in both if wheels[k] >= frames[k]])


def rejected(path: str) -> dict[str, dict[str, int]]:
    """Each service's rejected messages per stream, as its last recorded health says."""
    keys = {record.stream_key(f"{s}/health"): s for s in SERVICES}
    last: dict[str, dict[str, int]] = {}
    for ch, m in record.messages(path, list(keys), ordered=False):
        try:
            last[keys[ch.topic]] = msgs.decode(m.data, msgs.Health).rejected
        except msgs.MessageError:
            continue
    return {s: r for s, r in last.items() if any(r.values())}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="soak", description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--policy", default="", help="a trained pursuit table (default: train one)")
    ap.add_argument("--keep", default="", help="keep the recording in this directory")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        where = args.keep or tmp
        os.makedirs(where, exist_ok=True)
        policy = args.policy
        if not policy:
            policy = os.path.join(where, "pursuit.npz")
            print("soak: training a pursuit policy", flush=True)
            subprocess.run(CLI + ["train", "pursuit", "-o", policy], check=True,
                           stdout=subprocess.DEVNULL)
        rec = os.path.join(where, "soak.mcap")
        if os.path.exists(rec):  # an earlier soak's (the recorder would not overwrite it)
            os.remove(rec)
        seconds = args.minutes * 60
        print(f"soak: realtime childhood for {args.minutes:g} min, recording {rec}", flush=True)
        with Up("childhood", "--policy", policy, "--clock", "realtime", "--record", rec,
                "--duration", str(seconds + 600)) as up:
            t0 = time.monotonic()
            time.sleep(min(60.0, seconds / 10))  # warmed up: allocations settled
            first = {s: pids[-1] for s, pids in up.pids().items()}
            start = {s: rss_kb(p) for s, p in first.items()}
            time.sleep(max(0.0, seconds - (time.monotonic() - t0)))  # the soak itself
            pids = up.pids()
            end = {s: rss_kb(p[-1]) for s, p in pids.items()}
            code = up.stop(timeout=60)
        restarts = sum(len(p) - 1 for p in pids.values())
        _, stats = record.info(rec)
        lost = {name: s.seqs.lost for name, s in stats.items() if s.seqs.lost}
        n_lost = sum(lost.values())
        lat = latencies_ms(rec)
        growth = {s: 100.0 * (end[s] - start[s]) / start[s] for s in start
                  if start.get(s) and end.get(s)}
        for s in sorted(start):
            print(f"soak: {s:9s} RSS {start[s] or 0:8d} kB -> {end.get(s) or 0:8d} kB "
                  f"({growth.get(s, float('nan')):+.1f} %)", flush=True)
        for name, n in sorted(lost.items()):
            print(f"soak: lost {n} on {name}")
        recorder_lost = [ln for ln in up.lines if "lost" in ln and "recorder" in ln][-1:]
        print("soak: " + (recorder_lost[0] if recorder_lost else "recorder said nothing of "
                          "losses"), flush=True)
        refused = rejected(rec)
        for name, per_stream in sorted(refused.items()):
            print(f"soak: {name} rejected {per_stream}", flush=True)
        p99 = float(np.percentile(lat, 99)) if len(lat) else float("nan")
        worst = max(growth.values()) if growth else float("nan")
        ok = n_lost == 0 and restarts == 0 and worst < 5.0 and code == 0
        print(f"SOAK minutes={args.minutes:g} frames={len(lat)} lost={n_lost} "
              f"rss_growth_max_pct={worst:.2f} p99_frame_to_wheel_ms={p99:.2f} "
              f"median_frame_to_wheel_ms={float(np.median(lat)) if len(lat) else float('nan'):.2f}"
              f" rejected={sum(sum(r.values()) for r in refused.values())}"
              f" restarts={restarts} exit={code} ok={int(ok)}", flush=True)
        return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

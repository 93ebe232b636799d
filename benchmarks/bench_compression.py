"""record-compression: each chunk compression of the recorder against none, on a babyhood-like
stream: world_sim's rendered frames (with the sensor's noise) and a step's small messages.
For zstd and lz4, the file's size against none's (ratio = how many times smaller) and the write
rate against none's, the three writers interleaved in each repeat. Pass a recording's path to
measure on it instead (e.g. `make demo`'s runs/demo/babyhood.mcap)."""

from __future__ import annotations

import os
import sys
import tempfile
import time

from benchmarks.common import REPEATS, report
from roboinfant.messages import msgs
from roboinfant.recording import record
from roboinfant.world_sim.core import World
from roboinfant.world_sim.envs import PRESETS


def stream(frames: int = 1000) -> list[tuple[str, bytes, int]]:
    """(key, bytes, log time) of ``frames`` wandering steps: a frame and a wheel command each."""
    world, out = World(PRESETS["empty"], seed=0), []
    for k in range(frames):
        out.append((record.stream_key("camera/frame"), msgs.encode(msgs.Frame(
            t=world.state.t, seq=k, frame_seq=k, episode=0, image=world.render())), 2 * k))
        out.append((record.stream_key("motor/wheels"), msgs.encode(msgs.WheelCommand(
            t=world.state.t, seq=k, frame_seq=k, action=k % 25, omega_r=2.0, omega_l=3.0,
            reason="action")), 2 * k + 1))
        world.step(2.0, 3.0)
    return out


def write(messages: list[tuple[str, bytes, int]], compression: str, path: str) -> tuple[float,
                                                                                        int]:
    """(seconds, bytes) to write ``messages`` as the recorder does, flushing every 400."""
    t0 = time.perf_counter()
    w = record.RecordingWriter(path, None, compression)
    for i, (key, data, t) in enumerate(messages):
        w.write(key, data, t)
        if i % 400 == 399:
            w.flush()
    w.close()
    return time.perf_counter() - t0, os.path.getsize(path)


def main(source: str | None = None, repeats: int = REPEATS) -> int:
    if source:
        messages = [(ch.topic, m.data, m.log_time)
                    for ch, m in record.messages(source, None, record.Recording(source))]
    else:
        messages = stream()
    mb = sum(len(d) for _, d, _ in messages) / 1e6
    rate: dict[str, list[float]] = {c: [] for c in record.COMPRESSIONS}
    size: dict[str, list[float]] = {c: [] for c in record.COMPRESSIONS}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            for c in record.COMPRESSIONS:
                secs, n = write(messages, c, os.path.join(tmp, f"{c}.mcap"))
                rate[c].append(mb / secs)
                size[c].append(n / 1e6)
    for c in ("zstd", "lz4"):
        report(f"record-size-{c}", size[c], size["none"], "MB", higher_is_better=False)
        report(f"record-write-{c}", rate[c], rate["none"], "MB/s", higher_is_better=True)
    print(f"record-compression: {len(messages)} messages, {mb:.0f} MB of payload "
          f"({source or 'rendered wandering'})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else None))

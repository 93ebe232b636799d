"""loop-bound: the lockstep loop over the bus against its transport limit, measured in the same
run, with shared memory (the default) and without it (``--no-shm``). The limit is
1 / (one-process step time + the raw frame hop + 4 x the raw small hop): five sequential hops
(frame, flow, proposal, action, wheels), each costing at least raw zenoh's own on the same
transport. A raw hop is half the round trip of a raw zenoh ping-pong between two peer processes
on one router, as `up` runs its services (``bench_peers.bus_pair``): the frame's 76,800 B from
a shared-memory pool (or over the loopback, for the line without it), the others 64 B. Each
repeat measures them all, interleaved; the line is their medians.

After it, where each hop's time goes beyond raw zenoh: the codec's share (encoding and decoding
that hop's message, timed in this process) and the rest (the handler's thread hand-off, the
liveliness and sequence checks, the core's own work is not in it: it is in the one-process
step).
"""

from __future__ import annotations

import statistics
import sys

import numpy as np

from benchmarks.bench_loop import in_process, over_bus
from benchmarks.bench_peers import bus_pair
from benchmarks.common import REPEATS, best_time, report
from roboinfant.messages import msgs
from roboinfant.runtime import bus
from tests.integration.harness import free_endpoint

HOPS = 5  # world_sim -> tracker -> learner -> arbiter -> motor -> world_sim


def raw_hops(transport: str, rounds: int = 400) -> tuple[float, float]:
    """Seconds of one raw zenoh hop between two peer processes on one router, for a frame and
    for 64 B, on ``transport`` (shm or net): half the median round trip of each ping-pong."""
    ep = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    try:
        return tuple(bus_pair("raw", ep, size, rounds, transport) / 2e6
                     for size in (76_800, 64))
    finally:
        router.close()


def codec_per_hop() -> dict[str, float]:
    """Seconds to encode and decode each hop's message once (the best of several rounds)."""
    img = np.random.default_rng(0).integers(0, 256, (240, 320), dtype=np.uint8)
    z = np.zeros((7, 7, 2), np.float32)
    hop_msgs = {
        "camera/frame": msgs.Frame(t=0.0, seq=0, frame_seq=0, episode=0, image=img),
        "tracker/flow": msgs.FlowField(t=0.0, seq=0, frame_seq=0, vectors=z,
                                       sad=np.zeros((7, 7), np.int32),
                                       valid=np.ones((7, 7), bool), centers=z),
        "behavior/babble": msgs.BehaviorProposal(t=0.0, seq=0, frame_seq=0, behavior="babble",
                                                 action=3, values=np.zeros(25, np.float32),
                                                 active=True),
        "arbiter/action": msgs.Action(t=0.0, seq=0, frame_seq=0, action=3, source="babble"),
        "motor/wheels": msgs.WheelCommand(t=0.0, seq=0, frame_seq=0, action=3, omega_r=1.0,
                                          omega_l=1.0, reason="action"),
    }
    out = {}
    for name, m in hop_msgs.items():
        data, cls = msgs.encode(m), type(m)
        out[name] = best_time(lambda m=m, data=data, cls=cls: (msgs.encode(m),
                                                               msgs.decode(data, cls)))
    return out


def main(seconds: float = 4.0, repeats: int = REPEATS) -> int:
    loop: dict[str, list[float]] = {"shm": [], "net": []}
    limit: dict[str, list[float]] = {"shm": [], "net": []}
    steps, frame_hops, small_hops = [], [], []
    for _ in range(repeats):
        step = 1.0 / in_process(seconds)
        steps.append(step)
        for transport, flags in (("shm", ()), ("net", ("--no-shm",))):
            loop[transport].append(over_bus(seconds, *flags))
            frame, small = raw_hops(transport)
            if transport == "shm":
                frame_hops.append(frame)
                small_hops.append(small)
            limit[transport].append(1.0 / (step + frame + (HOPS - 1) * small))
    report("loop-bound", loop["shm"], limit["shm"], "steps/s", higher_is_better=True)
    report("loop-bound-no-shm", loop["net"], limit["net"], "steps/s", higher_is_better=True)
    report("loop-shm-gain", loop["shm"], loop["net"], "steps/s", higher_is_better=True)
    step, rate = statistics.median(steps), statistics.median(loop["shm"])
    frame, small = statistics.median(frame_hops), statistics.median(small_hops)
    hop = (frame + (HOPS - 1) * small) / HOPS
    extra = (1.0 / rate - step) / HOPS - hop  # each hop's time beyond raw zenoh's
    codec = codec_per_hop()
    print(f"loop-bound: {rate:.0f} steps/s over the bus against a limit of "
          f"{statistics.median(limit['shm']):.0f} (one-process step {1e6 * step:.0f} us, raw "
          f"hops {1e6 * frame:.0f} us for the frame, {1e6 * small:.0f} us for 64 B, shared "
          "memory; target ratio >= 0.8)", flush=True)
    print(f"loop-bound: per hop, {1e6 * extra:.0f} us beyond raw zenoh's {1e6 * hop:.0f} us; "
          "the codec's share of it: " + ", ".join(f"{k} {1e6 * v:.0f} us"
                                                  for k, v in codec.items())
          + f"; the rest {1e6 * (extra - statistics.mean(codec.values())):.0f} us a hop on "
          "average (thread hand-offs, checks, health)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

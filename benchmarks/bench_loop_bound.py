"""loop-bound: the lockstep loop over the bus against its transport limit, measured in the same
run. The limit is 1 / (one-process step time + 5 x the raw zenoh hop): five sequential hops
(frame, flow, proposal, action, wheels), each costing at least raw zenoh's own. The raw hop is
half the round trip of a 64 B raw zenoh ping-pong between two processes on one router, as `up`
connects them. Each repeat measures the three, interleaved; the line is their medians.

After it, where each hop's time goes beyond raw zenoh: the codec's share (encoding and decoding
that hop's message, timed in this process) and the rest (the handler's thread hand-off, the
liveliness and sequence checks, the core's own work is not in it: it is in the one-process
step).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import threading
import time

import numpy as np

from benchmarks.bench_loop import in_process, over_bus
from benchmarks.common import REPEATS, best_time, report
from roboinfant.messages import msgs
from roboinfant.runtime import bus
from tests.integration.harness import free_endpoint

HOPS = 5  # world_sim -> tracker -> learner -> arbiter -> motor -> world_sim


def raw_hop(pings: int = 400) -> float:
    """Seconds of one raw zenoh hop between two processes on one router: half the median
    round trip of a 64 B ping-pong."""
    ep = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    pong = subprocess.Popen([sys.executable, "-m", "benchmarks.pong", ep],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    session = None
    try:
        if pong.stdout is None or pong.stdout.readline().strip() != "ready":
            raise RuntimeError("the pong process did not start")
        session = bus.open_session(bus.BusConfig(connect=(ep,)))
        got = threading.Event()
        sub = session.declare_subscriber("bench/pong", lambda s: got.set())
        pub = session.declare_publisher("bench/ping")
        payload = bytes(64)
        while not got.is_set():  # ready when a ping comes back (the routes are in place)
            pub.put(payload)
            got.wait(0.05)
        rtts = []
        for _ in range(pings):
            got.clear()
            t0 = time.perf_counter()
            pub.put(payload)
            if not got.wait(5.0):
                raise RuntimeError("a ping was lost")
            rtts.append(time.perf_counter() - t0)
        sub.undeclare()
        pub.undeclare()
        return statistics.median(rtts) / 2
    finally:
        if session is not None:
            session.close()
        if pong.stdin is not None:
            pong.stdin.close()
        pong.wait(timeout=10)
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
    loop, limit, hops, steps = [], [], [], []
    for _ in range(repeats):
        loop.append(over_bus(seconds))
        step = 1.0 / in_process(seconds)
        hop = raw_hop()
        steps.append(step)
        hops.append(hop)
        limit.append(1.0 / (step + HOPS * hop))
    report("loop-bound", loop, limit, "steps/s", higher_is_better=True)
    step, hop, rate = statistics.median(steps), statistics.median(hops), statistics.median(loop)
    extra = (1.0 / rate - step) / HOPS - hop  # each hop's time beyond raw zenoh's
    codec = codec_per_hop()
    print(f"loop-bound: {rate:.0f} steps/s over the bus against a limit of "
          f"{statistics.median(limit):.0f} (one-process step {1e6 * step:.0f} us, raw hop "
          f"{1e6 * hop:.0f} us, target ratio >= 0.8)", flush=True)
    print(f"loop-bound: per hop, {1e6 * extra:.0f} us beyond raw zenoh's {1e6 * hop:.0f} us; "
          "the codec's share of it: " + ", ".join(f"{k} {1e6 * v:.0f} us"
                                                  for k, v in codec.items())
          + f"; the rest {1e6 * (extra - statistics.mean(codec.values())):.0f} us a hop on "
          "average (thread hand-offs, checks, health)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

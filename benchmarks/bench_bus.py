"""bus-hop-local: our typed publish-to-handler time for a frame against raw zenoh put/subscribe.

One router, two client sessions, all in this process; ping-pong one message at a time and take
the median over many hops, ours and raw interleaved round by round.
"""

from __future__ import annotations

import statistics
import sys
import threading
import time

import numpy as np

from benchmarks.common import report
from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus
from tests.integration.harness import free_endpoint


def main(rounds: int = 5, hops: int = 200) -> int:
    ep = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    client = bus.BusConfig(connect=(ep,))
    image = np.random.default_rng(0).integers(0, 256, (240, 320), dtype=np.uint8)
    frame = msgs.Frame(t=0.0, seq=0, frame_seq=0, episode=0, image=image)
    raw_bytes = msgs.encode(frame)
    got = threading.Event()
    try:
        with bus.Node("world_sim", client) as a, bus.Node("tracker", client) as b:
            pub = a.publisher("camera/frame")
            a.announce()  # b accepts camera/frame only from the robot's world_sim
            b.subscribe("camera/frame", lambda m: got.set())
            raw_pub = a.session.declare_publisher(topics.key("bench/raw"))
            raw_sub = b.session.declare_subscriber(
                topics.key("bench/raw"), lambda s: (s.payload.to_bytes(), got.set()))
            for send in (lambda: pub.put(frame), lambda: raw_pub.put(raw_bytes)):
                got.clear()  # ready when a message gets through (declarations have propagated)
                while not got.is_set():
                    send()
                    got.wait(0.05)

            def hop(send) -> float:
                got.clear()
                t0 = time.perf_counter()
                send()
                if not got.wait(5.0):
                    raise RuntimeError("message lost")
                return time.perf_counter() - t0

            ours: list[float] = []  # each round's median hop, the rounds alternating
            raw: list[float] = []
            for _ in range(rounds):
                ours.append(1e6 * statistics.median(hop(lambda: pub.put(frame))
                                                    for _ in range(hops)))
                raw.append(1e6 * statistics.median(hop(lambda: raw_pub.put(raw_bytes))
                                                   for _ in range(hops)))
            raw_sub.undeclare()
            raw_pub.undeclare()
    finally:
        router.close()
    report("bus-hop-local", ours, raw, "us", higher_is_better=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())

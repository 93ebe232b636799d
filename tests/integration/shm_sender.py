"""A world_sim node that sends numbered frames, for the shared-memory tests.

``python -m tests.integration.shm_sender ENDPOINT FRAMES [--no-shm]``: a zenoh peer joining the
router at ENDPOINT; once a line comes on stdin, and the test's subscriber is known, it sends
FRAMES frames, frame k's image filled with k % 251 (so a kept array shows whether its bytes
were written again), says ``sent N shm=S full=F`` (S of them from shared memory, F that found
the pool full) and exits when stdin closes. It says ``ready`` once announced.
"""

from __future__ import annotations

import sys
import threading

import numpy as np

from roboinfant.messages import msgs
from roboinfant.runtime import bus


def image(k: int) -> np.ndarray:
    """Frame k's image."""
    return np.full((240, 320), k % 251, np.uint8)


def main(argv: list[str]) -> int:
    endpoint, frames = argv[0], int(argv[1])
    cfg = bus.BusConfig(mode="peer", connect=(endpoint,), shared_memory="--no-shm" not in argv)
    with bus.Node("world_sim", cfg) as node:
        pub = node.publisher("camera/frame")
        node.announce()
        print("ready", flush=True)
        sys.stdin.readline()
        matched = threading.Event()  # the test's subscriber is known: nothing is sent to nobody
        listener = pub._pub.declare_matching_listener(
            lambda status: matched.set() if status.matching else None)
        if pub._pub.matching_status or matched.wait(30.0):
            pass
        listener.undeclare()
        for k in range(frames):
            pub.put(msgs.Frame(t=k / 30, seq=0, frame_seq=k, episode=0, image=image(k)))
        pool = node.pool
        print(f"sent {frames} shm={pool.sent if pool else 0} full={pool.full if pool else 0}",
              flush=True)
        sys.stdin.read()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

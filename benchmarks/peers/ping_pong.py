"""One side of a ping-pong between two processes, through roboinfant's bus or raw zenoh.

``python -m benchmarks.peers.ping_pong {ours|raw} {ping|pong} ENDPOINT BYTES ROUNDS [MODE [WAIT
[TRANSPORT]]]``

ours: the ping is a world_sim node publishing ``camera/frame`` (a Frame whose image is BYTES),
the pong a tracker node answering each with ``tracker/flow`` (a FlowField of the same size, to
within 20 bytes: its four grids one row of cells),
both zenoh peers connected to the router at ENDPOINT, as ``up`` runs them (MODE ``client``:
through the router). raw: two zenoh sessions of the same mode echo the ping's encoded Frame
bytes on two keys. The ping prints the round-trip times, µs, as one JSON list after the
warm-up. TRANSPORT ``shm`` (the default) sends payloads of 4 KB and more from shared memory,
ours through each node's pool, raw through a pool of its own the same way; ``net`` turns shared
memory off in both sessions (``--no-shm``): every byte crosses the loopback.

The ping sends each next ping from the handler of the last answer, as a service answers a
message in its handler (world_sim steps on the wheel command it receives) and as dora's ping
node answers its pong in its event loop. WAIT ``main`` instead has the main thread wait for
each answer and send the next (how this benchmark timed before: one more thread wake a trip).
Each ping carries its number (ours: the Frame's ``frame_seq``; raw: the last 8 bytes), so an
answer to a ping that is not the last one is ignored.
"""

from __future__ import annotations

import json
import sys
import threading
import time

import numpy as np
import zenoh

from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus, shm

WARMUP = 50


def image_of(size: int) -> np.ndarray:
    """A uint8 image of ``size`` bytes: 240x320 for a frame, a colour VGA frame's bytes as
    480 rows of 1920 (Frame is grayscale), else one row."""
    shapes = {76_800: (240, 320), 921_600: (480, 1920)}
    return np.zeros(shapes.get(size, (1, size)), np.uint8)


def flow_grids(size: int) -> dict[str, np.ndarray]:
    """The tracker's answer's arrays, about ``size`` bytes: its four grids one row of m cells
    (vectors and centres 8 bytes a cell, SAD 4, validity 1)."""
    m = max(size // 21, 1)
    return {"vectors": np.zeros((1, m, 2), np.float32), "sad": np.zeros((1, m), np.int32),
            "valid": np.zeros((1, m), bool), "centers": np.zeros((1, m, 2), np.float32)}


def ours(role: str, cfg: bus.BusConfig, size: int, rounds: int,
         wait: str = "chain") -> list[float]:
    """Ping-pong through typed nodes; the ping returns its round trips."""
    if role == "pong":
        with bus.Node("tracker", cfg) as node:
            pub = node.publisher("tracker/flow")
            grids = flow_grids(size)

            def echo(f: msgs.Frame) -> None:
                pub.put(msgs.FlowField(t=f.t, seq=0, frame_seq=f.frame_seq, **grids))
            node.subscribe("camera/frame", echo)
            node.announce()
            node.spin()  # until the ping's end stops us (SIGTERM)
        return []
    with bus.Node("world_sim", cfg) as node:
        pub = node.publisher("camera/frame")
        image = image_of(size)
        trips = Trips(lambda k: pub.put(msgs.Frame(t=0.0, seq=0, frame_seq=k, episode=0,
                                                   image=image)), rounds, wait)
        node.subscribe("tracker/flow", lambda m: trips.answer(m.frame_seq))
        node.announce()
        return trips.run()


def raw(role: str, cfg: bus.BusConfig, size: int, rounds: int,
        wait: str = "chain") -> list[float]:
    """Ping-pong of the same Frame bytes through plain zenoh sessions."""
    session = bus.open_session(cfg)
    pool = shm.SharedPool() if cfg.shared_memory else None

    def put(pub: zenoh.Publisher, data: bytes | bytearray) -> None:
        pub.put(data if pool is None else pool.payload(data))
    try:
        if role == "pong":
            out = session.declare_publisher(topics.key("bench/pong"))
            session.declare_subscriber(topics.key("bench/ping"),
                                       lambda s: put(out, s.payload.to_bytes()))
            threading.Event().wait()  # until SIGTERM
        out = session.declare_publisher(topics.key("bench/ping"))
        data = bytearray(msgs.encode(msgs.Frame(t=0.0, seq=0, frame_seq=0, episode=0,
                                                image=image_of(size))))

        def send(k: int) -> None:
            data[-8:] = k.to_bytes(8, "little")  # within the image's bytes: its number
            put(out, data)
        trips = Trips(send, rounds, wait)
        session.declare_subscriber(topics.key("bench/pong"), lambda s: trips.answer(
            int.from_bytes(s.payload.to_bytes()[-8:], "little")))
        return trips.run()
    finally:
        session.close()


class Trips:
    """Round trips one at a time: ``send(k)`` sends ping ``k``; ``answer(k)`` is called when an
    answer to ping ``k`` arrives."""

    def __init__(self, send, rounds: int, wait: str) -> None:
        self.send, self.rounds, self.chain = send, rounds, wait != "main"
        self.times: list[float] = []
        self.k, self.t0, self.chained, self.first = 0, 0.0, False, 0
        self.got, self.done = threading.Event(), threading.Event()
        self.lock = threading.Lock()

    def answer(self, k: int) -> None:
        t = time.perf_counter()
        with self.lock:
            if k != self.k:
                return  # a late answer to an earlier ping (while the pong was coming up)
            if not self.chained:
                self.got.set()
                return
            if k >= self.first:
                self.times.append((t - self.t0) * 1e6)
            if len(self.times) >= self.rounds:
                self.done.set()
            else:
                self._next()

    def _next(self) -> None:
        self.k += 1
        self.t0 = time.perf_counter()
        self.send(self.k)

    def _one(self, timeout: float) -> bool:
        """Send the next ping from this thread and wait for its answer."""
        with self.lock:
            self.got.clear()
            self._next()
        return self.got.wait(timeout)

    def run(self) -> list[float]:
        """Ping until the first answer (the pong is up), then time ``rounds`` round trips after
        WARMUP ones."""
        while not self._one(0.1):
            pass
        if not self.chain:
            for i in range(WARMUP + self.rounds):
                t0 = time.perf_counter()
                if not self._one(5.0):
                    raise RuntimeError("a round trip was lost")
                if i >= WARMUP:
                    self.times.append((time.perf_counter() - t0) * 1e6)
            return self.times
        with self.lock:
            self.chained, self.first = True, self.k + 1 + WARMUP  # numbers go on
            self._next()
        if not self.done.wait(10.0 + (WARMUP + self.rounds) * 0.05):
            raise RuntimeError("a round trip was lost")
        return self.times


def main(argv: list[str]) -> int:
    kind, role, endpoint, size, rounds = argv[0], argv[1], argv[2], int(argv[3]), int(argv[4])
    mode = argv[5] if len(argv) > 5 else "peer"  # as `up` runs its services on its own host
    wait = argv[6] if len(argv) > 6 else "chain"
    transport = argv[7] if len(argv) > 7 else "shm"
    cfg = bus.BusConfig(mode=mode, connect=(endpoint,), shared_memory=transport == "shm")
    times = (ours if kind == "ours" else raw)(role, cfg, size, rounds, wait)
    if role == "ping":
        print(json.dumps(times), flush=True)
    return 0


if __name__ == "__main__":
    zenoh.init_log_from_env_or("error")
    sys.exit(main(sys.argv[1:]))

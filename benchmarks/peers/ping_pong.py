"""One side of a ping-pong between two processes, through roboinfant's bus or raw zenoh.

``python -m benchmarks.peers.ping_pong {ours|raw} {ping|pong} ENDPOINT BYTES ROUNDS [MODE]``

ours: the ping is a world_sim node publishing ``camera/frame`` (a Frame whose image is BYTES),
the pong a tracker node answering each with ``tracker/flow`` (a FlowField of the same size),
both zenoh peers connected to the router at ENDPOINT, as ``up`` runs them (MODE ``client``:
through the router). raw: two zenoh sessions of the same mode echo the ping's encoded Frame
bytes on two keys. The ping prints the round-trip times, µs, as
one JSON list after the warm-up.
"""

from __future__ import annotations

import json
import sys
import threading
import time

import numpy as np
import zenoh

from roboinfant import bus, msgs, topics

WARMUP = 50


def image_of(size: int) -> np.ndarray:
    """A uint8 image of ``size`` bytes: 240x320 for a frame, else one row."""
    return np.zeros((240, 320), np.uint8) if size == 76_800 else np.zeros((1, size), np.uint8)


def vectors_of(size: int) -> np.ndarray:
    """FlowField vectors (rows, cols, 2) float32 of ``size`` bytes."""
    return np.zeros((1, size // 8, 2), np.float32)


def ours(role: str, cfg: bus.BusConfig, size: int, rounds: int) -> list[float]:
    """Ping-pong through typed nodes; the ping returns its round trips."""
    empty2, empty3 = np.zeros((0, 0)), np.zeros((0, 0, 2), np.float32)
    got = threading.Event()
    if role == "pong":
        with bus.Node("tracker", cfg) as node:
            pub = node.publisher("tracker/flow")
            reply = vectors_of(size)

            def echo(f: msgs.Frame) -> None:
                pub.put(msgs.FlowField(t=f.t, seq=0, frame_seq=f.frame_seq, vectors=reply,
                                       sad=empty2.astype(np.int32), valid=empty2.astype(bool),
                                       centers=empty3))
            node.subscribe("camera/frame", echo)
            node.announce()
            node.spin()  # until the ping's end stops us (SIGTERM)
        return []
    with bus.Node("world_sim", cfg) as node:
        pub = node.publisher("camera/frame")
        want = {"seq": -1}
        node.subscribe("tracker/flow",
                       lambda m: got.set() if m.frame_seq == want["seq"] else None)
        node.announce()
        image = image_of(size)
        return _loop(lambda k: (want.__setitem__("seq", k), pub.put(
            msgs.Frame(t=0.0, seq=0, frame_seq=k, episode=0, image=image))), got, rounds)


def raw(role: str, cfg: bus.BusConfig, size: int, rounds: int) -> list[float]:
    """Ping-pong of the same Frame bytes through plain zenoh sessions."""
    session = bus.open_session(cfg)
    got = threading.Event()
    try:
        if role == "pong":
            out = session.declare_publisher(topics.key("bench/pong"))
            session.declare_subscriber(topics.key("bench/ping"),
                                       lambda s: out.put(s.payload.to_bytes()))
            threading.Event().wait()  # until SIGTERM
        out = session.declare_publisher(topics.key("bench/ping"))
        session.declare_subscriber(topics.key("bench/pong"),
                                   lambda s: (s.payload.to_bytes(), got.set()))
        data = msgs.encode(msgs.Frame(t=0.0, seq=0, frame_seq=0, episode=0,
                                      image=image_of(size)))
        return _loop(lambda _k: out.put(data), got, rounds)
    finally:
        session.close()


def _loop(send, got: threading.Event, rounds: int) -> list[float]:
    """Send until the first answer (the pong is up), then time ``rounds`` round trips."""
    k = 0
    while True:
        got.clear()
        send(k)
        k += 1
        if got.wait(0.1):
            break
    times = []
    for i in range(WARMUP + rounds):
        got.clear()
        t0 = time.perf_counter()
        send(k)
        k += 1
        if not got.wait(5.0):
            raise RuntimeError("a round trip was lost")
        if i >= WARMUP:
            times.append((time.perf_counter() - t0) * 1e6)
    return times


def main(argv: list[str]) -> int:
    kind, role, endpoint, size, rounds = argv[0], argv[1], argv[2], int(argv[3]), int(argv[4])
    mode = argv[5] if len(argv) > 5 else "peer"  # as `up` runs its services on its own host
    cfg = bus.BusConfig(mode=mode, connect=(endpoint,))
    times = (ours if kind == "ours" else raw)(role, cfg, size, rounds)
    if role == "ping":
        print(json.dumps(times), flush=True)
    return 0


if __name__ == "__main__":
    zenoh.init_log_from_env_or("error")
    sys.exit(main(sys.argv[1:]))

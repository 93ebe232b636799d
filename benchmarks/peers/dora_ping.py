"""dora-rs ping node: sends SIZE bytes (a pyarrow uint8 array), times each answer from the
pong, and writes the ROUNDS round trips, µs, as JSON to OUT. Run by ``dora run``."""

import json
import os
import time

import numpy as np
import pyarrow as pa
from dora import Node

SIZE, ROUNDS, OUT = int(os.environ["SIZE"]), int(os.environ["ROUNDS"]), os.environ["OUT"]
WARMUP = 50


def main() -> None:
    node = Node()
    data = pa.array(np.zeros(SIZE, np.uint8))
    times: list[float] = []
    sent, t0 = 0, 0.0
    for event in node:
        if event["type"] != "INPUT":
            if event["type"] == "STOP":
                break
            continue
        if event["id"] == "tick" and sent:
            continue  # the timer only starts the exchange
        if event["id"] == "pong":
            if sent > WARMUP:
                times.append((time.perf_counter() - t0) * 1e6)
            if len(times) >= ROUNDS:
                break
        t0 = time.perf_counter()
        node.send_output("ping", data)
        sent += 1
    with open(OUT, "w") as fh:
        json.dump(times, fh)


main()

"""A raw zenoh pong in its own process, for ``bench_loop_bound``: every sample on
``bench/ping`` is put back on ``bench/pong`` as it came (client of the router at argv[1]).
It says ``ready`` on stdout once declared and stops when stdin closes."""

from __future__ import annotations

import sys

from roboinfant.runtime import bus


def main(endpoint: str) -> int:
    session = bus.open_session(bus.BusConfig(connect=(endpoint,)))
    try:
        pub = session.declare_publisher("bench/pong")
        sub = session.declare_subscriber("bench/ping", lambda s: pub.put(s.payload.to_bytes()))
        print("ready", flush=True)
        sys.stdin.read()  # until the benchmark closes our stdin
        sub.undeclare()
        pub.undeclare()
    finally:
        session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))

"""A slow, lossy link in user space, for kernels without netem: a TCP relay that holds every
segment from the client for DELAY ± JITTER (in order, as a queueing link does) and holds 1 % of
them one retransmission timeout longer, which is what a lost segment costs a TCP stream. Like
netem on the client host's interface, only what the client sends is degraded.

    python -m tests.integration.slow_link LISTEN_HOST:PORT TARGET_HOST:PORT [delay jitter loss]

It prints "ready" once listening; SIGTERM stops it.
"""

from __future__ import annotations

import asyncio
import random
import signal
import sys
import time

RTO = 0.2  # s, Linux's minimum retransmission timeout


async def pump(reader: asyncio.StreamReader, writer: asyncio.StreamWriter, delay: float,
               jitter: float, loss: float, rng: random.Random) -> None:
    """Copy one direction, each chunk due delay ± jitter later (never before the one ahead)."""
    queue: asyncio.Queue = asyncio.Queue()

    async def send() -> None:
        while True:
            due, data = await queue.get()
            if data is None:
                break
            wait = due - time.monotonic()
            if wait > 0:
                await asyncio.sleep(wait)
            writer.write(data)
            await writer.drain()
        writer.close()

    sender = asyncio.create_task(send())
    last = 0.0
    try:
        while data := await reader.read(65536):
            hold = max(0.0, rng.gauss(delay, jitter / 2)) + (RTO if rng.random() < loss else 0)
            last = max(last, time.monotonic() + hold)
            await queue.put((last, data))
    except ConnectionError:
        pass
    await queue.put((0.0, None))
    await sender


async def main(listen: str, target: str, delay: float, jitter: float, loss: float) -> None:
    rng = random.Random(7)
    th, tp = target.rsplit(":", 1)

    async def on_client(r: asyncio.StreamReader, w: asyncio.StreamWriter) -> None:
        try:
            ur, uw = await asyncio.open_connection(th, int(tp))
        except OSError:
            w.close()
            return
        await asyncio.gather(pump(r, uw, delay, jitter, loss, rng),
                             pump(ur, w, 0.0, 0.0, 0.0, rng), return_exceptions=True)

    lh, lp = listen.rsplit(":", 1)
    server = await asyncio.start_server(on_client, lh, int(lp))
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    print("ready", flush=True)
    async with server:
        await stop.wait()


if __name__ == "__main__":
    a = sys.argv[1:]
    if len(a) not in (2, 5):
        sys.exit(__doc__)
    d, j, lo = (float(x) for x in a[2:]) if len(a) == 5 else (0.020, 0.005, 0.01)
    asyncio.run(main(a[0], a[1], d, j, lo))

"""peer-dora-frame, peer-dora-vga, peer-dora-64, bus-hop: ping-pong round trips between two
processes.

In one run, interleaved repeat by repeat:
- roboinfant's bus as ``up`` runs it: an embedded router, two nodes that meet as zenoh peers
  (world_sim's ``camera/frame`` out, tracker's ``tracker/flow`` back), typed and checked, with
  shared memory (each node's pool, the default) and without it (``--no-shm``);
- dora-rs: two Python nodes under ``dora run`` (no daemon to start), pyarrow uint8 arrays (dora
  sends every message over 4 KB through shared memory);
- raw zenoh: the same Frame bytes through two plain peer sessions on the same router, with a
  shared-memory pool of their own and without shared memory (bus-hop compares like with like:
  the bus's own cost; both are printed).
Sizes: a 320x240 frame (76,800 B), a colour VGA frame's bytes (640x480x3 = 921,600 B) and 64 B.
The ping sends each next ping from the handler of the last answer, as a service answers what it
receives and as dora's ping node answers its pong in its event loop. Each repeat times ROUNDS
round trips after a warm-up and keeps the median; the line reports the median of the repeats.
If dora-rs is not installed (``pip install -e '.[bench]'``, which ``make bench`` does), its
lines say so and are skipped.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

from benchmarks.common import report
from roboinfant.runtime import bus
from tests.integration.harness import free_endpoint

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIZES = {"frame": 76_800, "vga": 921_600, "64": 64}
NODE = [sys.executable, "-m", "benchmarks.peers.ping_pong"]


def env() -> dict[str, str]:
    """This interpreter's scripts first on PATH (dora starts ``python``), the repo importable."""
    bindir = os.path.dirname(sys.executable)
    return {**os.environ, "PATH": bindir + os.pathsep + os.environ.get("PATH", ""),
            "PYTHONPATH": ROOT + os.pathsep + os.environ.get("PYTHONPATH", "")}


def bus_pair(kind: str, endpoint: str, size: int, rounds: int, transport: str = "shm",
             mode: str = "peer", wait: str = "chain") -> float:
    """Median round trip, µs, of ``kind`` (ours or raw) between two processes, zenoh peers
    (as ``up`` runs its services) or clients of the router; each next ping sent from the
    handler of the last answer (``wait`` ``main``: from the ping's main thread);
    ``transport`` shm (large payloads from shared memory) or net (none)."""
    pong = subprocess.Popen(NODE + [kind, "pong", endpoint, str(size), "0", mode, wait,
                                    transport], env=env(), cwd=ROOT, stdout=subprocess.DEVNULL)
    try:
        out = subprocess.run(NODE + [kind, "ping", endpoint, str(size), str(rounds), mode, wait,
                                     transport],
                             env=env(), cwd=ROOT, capture_output=True, text=True, timeout=300,
                             check=True)
    finally:
        pong.terminate()
        try:
            pong.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pong.kill()
            pong.wait()
    return statistics.median(json.loads(out.stdout.strip().splitlines()[-1]))


def dora_cli() -> str | None:
    """The dora command beside this interpreter, or on PATH; None when not installed."""
    here = os.path.join(os.path.dirname(sys.executable), "dora")
    if os.path.exists(here):
        return here
    return shutil.which("dora")


def dora_pair(dora: str, size: int, rounds: int) -> float:
    """Median round trip, µs, between two dora-rs Python nodes (``dora run``)."""
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "times.json")
        flow = os.path.join(d, "dataflow.yml")
        peers = os.path.join(ROOT, "benchmarks", "peers")
        with open(flow, "w") as fh:
            fh.write(f"""nodes:
  - id: ping
    path: {peers}/dora_ping.py
    inputs:
      tick: dora/timer/millis/100
      pong: pong/pong
    outputs:
      - ping
    env:
      SIZE: "{size}"
      ROUNDS: "{rounds}"
      OUT: "{out}"
  - id: pong
    path: {peers}/dora_pong.py
    inputs:
      ping: ping/ping
    outputs:
      - pong
""")
        subprocess.run([dora, "run", flow, "--stop-after", "300s"], env=env(), cwd=d,
                       capture_output=True, text=True, timeout=330, check=True)
        with open(out) as fh:
            return statistics.median(json.load(fh))


def main(repeats: int = 5, rounds: int = 500) -> int:
    dora = dora_cli()
    endpoint = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(endpoint,)))
    res: dict[tuple[str, str], list[float]] = {}
    try:
        for _ in range(repeats):
            for name, size in SIZES.items():
                for kind in ("ours", "raw"):
                    for transport in ("shm", "net"):
                        res.setdefault((f"{kind}-{transport}", name), []).append(
                            bus_pair(kind, endpoint, size, rounds, transport))
                if dora:
                    res.setdefault(("dora", name), []).append(dora_pair(dora, size, rounds))
    finally:
        router.close()
    med = {k: statistics.median(v) for k, v in res.items()}
    for name in SIZES:
        print(f"peers {name}: ours {med['ours-shm', name]:.0f} us with shared memory, "
              f"{med['ours-net', name]:.0f} us without; raw zenoh {med['raw-shm', name]:.0f} us "
              f"with, {med['raw-net', name]:.0f} us without"
              + (f"; dora {med['dora', name]:.0f} us" if dora else "")
              + f" (median of {repeats} x {rounds})")
    for name in SIZES:
        if dora:
            report(f"peer-dora-{name}", res["ours-shm", name], res["dora", name], "us",
                   higher_is_better=False)
            report(f"peer-dora-{name}-no-shm", res["ours-net", name], res["dora", name], "us",
                   higher_is_better=False)
        else:
            print(f"peer-dora-{name}: skipped (dora-rs is not installed: "
                  "pip install -e '.[bench]')")
    for name in ("frame", "vga"):
        sfx = "" if name == "frame" else "-vga"
        report(f"bus-hop{sfx}", res["ours-shm", name], res["raw-shm", name], "us",
               higher_is_better=False)
        report(f"bus-hop{sfx}-vs-raw-no-shm", res["ours-shm", name], res["raw-net", name], "us",
               higher_is_better=False)
        report(f"bus-hop{sfx}-no-shm", res["ours-net", name], res["raw-net", name], "us",
               higher_is_better=False)
        report(f"shm-gain{sfx}", res["ours-shm", name], res["ours-net", name], "us",
               higher_is_better=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""loop-hosts: lockstep babyhood steps per second with the graph on three network namespaces
(A: router, world_sim, motor, arbiter; B: tracker; C: learner; mutual TLS and access control),
against the same graph and certificates on one host, in the same run. Needs root; without it
the line is skipped with the reason."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

from benchmarks.common import REPEATS, report
from tests.integration.harness import Collector, Up
from tests.integration.netns import A_B, A_C, A_ROOT, PORT, Hosts, graph_file, three


def rate(up: Up, seconds: float) -> float:
    """Steps per second counted from motor/wheels over ``seconds`` after warming up."""
    col = Collector(up.session(), ["motor/wheels"])
    col.wait(lambda m: len(m["motor/wheels"]) >= 100, timeout=60)
    n0, t0 = len(col.snapshot("motor/wheels")), time.perf_counter()
    time.sleep(seconds)  # the measurement window itself
    n1, t1 = len(col.snapshot("motor/wheels")), time.perf_counter()
    col.close()
    return (n1 - n0) / (t1 - t0)


def main(seconds: float = 4.0, repeats: int = REPEATS) -> int:
    if os.geteuid() != 0 or shutil.which("ip") is None:
        print("loop-hosts: skipped (needs root and iproute2 for network namespaces)")
        return 0
    with tempfile.TemporaryDirectory() as d:
        certs = os.path.join(d, "certs")
        subprocess.run([sys.executable, "-m", "roboinfant.cli", "certs", certs, "--hosts",
                        f"{A_ROOT},{A_B},{A_C}"], check=True, capture_output=True)
        g = graph_file(pathlib.Path(d) / "abc.toml", certs)
        ours, base = [], []
        for _ in range(repeats):  # one host, then three, brought up afresh each time
            with Up(g, "--duration", "600", certs=certs) as one:
                base.append(rate(one, seconds))
                one.stop()
            with Hosts() as net:
                with three(net, g, "--duration", "600") as a, \
                        Up(g, "--host", "b", connect=f"tls/{A_B}:{PORT}", prefix=net.run("b")), \
                        Up(g, "--host", "c", connect=f"tls/{A_C}:{PORT}", prefix=net.run("c")):
                    ours.append(rate(a, seconds))
    report("loop-hosts", ours, base, "steps/s", higher_is_better=True)
    print(f"loop-hosts: runs on three namespaces {', '.join(f'{r:.0f}' for r in ours)} "
          f"steps/s, on one host {', '.join(f'{r:.0f}' for r in base)} (target >= 0.8x)",
          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

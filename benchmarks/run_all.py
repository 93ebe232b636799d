"""Run every benchmark (`make bench`); each ends with one BENCH line."""

from __future__ import annotations

import os
import subprocess
import sys

BENCHES = ["benchmarks.bench_codec", "benchmarks.bench_tracker", "benchmarks.bench_target",
           "benchmarks.bench_peers", "benchmarks.bench_bus", "benchmarks.bench_loop",
           "benchmarks.bench_loop_bound",
           "benchmarks.bench_childhood", "benchmarks.bench_record", "benchmarks.bench_compression",
           "benchmarks.bench_learn",
           "benchmarks.bench_hosts", "benchmarks.bench_restart"]


def main() -> int:
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    failed = 0
    print("LOAD before " + load(), flush=True)
    for mod in BENCHES:
        print(f"== {mod}", flush=True)
        failed |= subprocess.run([sys.executable, "-m", mod], cwd=root, env=env).returncode
    print("LOAD after " + load(), flush=True)
    return 1 if failed else 0


def load() -> str:
    """This machine's load average (1, 5, 15 min) and cores: what else was running."""
    one, five, fifteen = os.getloadavg()
    return f"load1={one:.2f} load5={five:.2f} load15={fifteen:.2f} cores={os.cpu_count()}"


if __name__ == "__main__":
    sys.exit(main())

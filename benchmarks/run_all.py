"""Run every benchmark (`make bench`); each ends with one BENCH line."""

from __future__ import annotations

import os
import subprocess
import sys

BENCHES = ["benchmarks.bench_codec", "benchmarks.bench_tracker", "benchmarks.bench_target",
           "benchmarks.bench_peers", "benchmarks.bench_bus", "benchmarks.bench_loop",
           "benchmarks.bench_childhood", "benchmarks.bench_record", "benchmarks.bench_learn",
           "benchmarks.bench_hosts"]


def main() -> int:
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    failed = 0
    for mod in BENCHES:
        print(f"== {mod}", flush=True)
        failed |= subprocess.run([sys.executable, "-m", mod], cwd=root, env=env).returncode
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

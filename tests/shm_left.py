"""What `make test` leaves in /dev/shm: zenoh segments no live process holds.

``python -m tests.shm_left --save FILE`` notes the ones there before the tests;
``python -m tests.shm_left --since FILE`` fails, naming them, if the tests left any others
(a process killed holding shared memory whose segments nobody freed).
"""

from __future__ import annotations

import argparse
import json
import sys

from roboinfant.runtime import shm


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.shm_left")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--save", metavar="FILE")
    g.add_argument("--since", metavar="FILE")
    p.add_argument("--dir", default=shm.DIRECTORY, help="where the segments are")
    args = p.parse_args(argv)
    if args.save:
        with open(args.save, "w") as fh:
            json.dump(sorted(shm.segments(args.dir)), fh)
        return 0
    try:
        with open(args.since) as fh:
            before = set(json.load(fh))
    except (OSError, ValueError) as exc:
        print(f"shm_left: cannot read {args.since}: {exc}", file=sys.stderr)
        return 2
    left = sorted(set(shm.stale(args.dir)) - before)
    if left:
        print(f"make test left {len(left)} zenoh segments in {args.dir} that no process "
              f"holds: {', '.join(left)}", file=sys.stderr)
        return 1
    print(f"{args.dir}: nothing left behind")
    return 0


if __name__ == "__main__":
    sys.exit(main())

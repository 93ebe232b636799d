"""What `make test` leaves in /dev/shm.

``python -m tests.shm_left --save FILE`` notes the zenoh segments there before the tests;
``python -m tests.shm_left --since FILE`` then frees the new ones no live process holds, as `up`
does at the end of a run and as zenoh does when the next process on the host starts its shared
memory (zenoh itself leaves a 1.3 MB bookkeeping segment behind every process that allocated,
until then), says how many, and fails, naming them, if new segments are still held: a process
the tests left running.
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
    freed = shm.sweep(args.dir, min_age=0.0, only=shm.segments(args.dir) - before)
    left = sorted(shm.segments(args.dir) - before)
    if left:
        print(f"make test left {len(left)} zenoh segments in {args.dir} that a process still "
              f"holds: {', '.join(left)}", file=sys.stderr)
        return 1
    print(f"{args.dir}: nothing left behind"
          + (f" (freed {len(freed)} segments of processes that had exited)" if freed else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""`make mutants`: put each listed deliberate bug into the code, one at a time, run the tests
named for it, and say whether they caught it. Prints one line per mutant and
``MUTANTS caught=N/M``, naming any that survived; exits 1 if any did.

Each mutant is an exact text replacement in one file (``mutants.toml``); the file is restored
after its tests, also on Ctrl-C or a failing run. Not part of ``make test``.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LIST = os.path.join(os.path.dirname(os.path.abspath(__file__)), "mutants.toml")


def load(path: str) -> list[dict]:
    """The mutants of a list file; ValueError naming a bad entry."""
    with open(path, "rb") as fh:
        entries = tomllib.load(fh).get("mutant", [])
    for m in entries:
        missing = {"name", "file", "find", "replace", "tests"} - set(m)
        if missing:
            raise ValueError(f"{path}: mutant {m.get('name', '?')!r} lacks {sorted(missing)}")
        text = open(os.path.join(ROOT, m["file"])).read()
        if text.count(m["find"]) != 1:
            raise ValueError(f"mutant {m['name']!r}: its text occurs {text.count(m['find'])} "
                             f"times in {m['file']}, not once (the code moved: update the list)")
    return entries


class ListError(RuntimeError):
    """A mutant's tests could not run (not found, no tests, a usage error): the list is wrong."""


def run_one(m: dict, timeout: float) -> tuple[bool, float]:
    """(caught, seconds): apply the mutant, run its tests, restore the file. Only failing
    tests catch a mutant (pytest's exit code 1); a test that is not there raises ListError."""
    path = os.path.join(ROOT, m["file"])
    original = open(path).read()
    t0 = time.monotonic()
    try:
        with open(path, "w") as fh:
            fh.write(original.replace(m["find"], m["replace"], 1))
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
               *m["tests"]]
        try:
            r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
            if r.returncode not in (0, 1):
                tail = (r.stdout + r.stderr).strip().splitlines()[-1:] or [""]
                raise ListError(f"mutant {m['name']!r}: its tests did not run (pytest exit "
                                f"{r.returncode}: {tail[0]})")
            caught = r.returncode == 1
        except subprocess.TimeoutExpired:
            caught = True  # a hang is a failure the suite's timeout would report
    finally:
        with open(path, "w") as fh:
            fh.write(original)
    return caught, time.monotonic() - t0


def main(argv: list[str] | None = None) -> int:
    """Run every mutant (or those whose name contains --only) and print the tally."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="run only mutants whose name contains this")
    ap.add_argument("--timeout", type=float, default=900.0, help="s per mutant's tests")
    args = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # restore on SIGTERM too
    try:
        mutants = [m for m in load(LIST) if args.only in m["name"]]
    except (OSError, ValueError) as exc:
        print(f"mutants: {exc}", file=sys.stderr)
        return 2
    survived = []
    for m in mutants:
        try:
            caught, secs = run_one(m, args.timeout)
        except ListError as exc:
            print(f"mutants: {exc}", file=sys.stderr)
            return 2
        print(f"{'caught  ' if caught else 'SURVIVED'} {m['name']} ({secs:.0f} s)", flush=True)
        if not caught:
            survived.append(m["name"])
    print(f"MUTANTS caught={len(mutants) - len(survived)}/{len(mutants)}"
          + (f" survived: {'; '.join(survived)}" if survived else ""))
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())

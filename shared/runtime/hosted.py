"""``python -m roboinfant.runtime.hosted NAME [flags]``: a user's service that a graph added
from its module (``user_services``), run as the five are run: its config's flags and the bus's,
its step on a node through ``step.run_step``, standby, restarts and ``--replace`` as theirs."""

from __future__ import annotations

import sys

from roboinfant.runtime import user_services
from roboinfant.runtime.service import EXIT_CONFIG, run_service
from roboinfant.runtime.step import run_step


def main(argv: list[str] | None = None) -> int:
    """Run the added service named first in ``argv`` with the rest as its flags."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0].startswith("-"):
        print("usage: python -m roboinfant.runtime.hosted NAME [flags] (NAME: a service a "
              f"graph adds from a user's module, said in {user_services.ENV})", file=sys.stderr)
        return EXIT_CONFIG
    name, rest = argv[0], argv[1:]
    try:
        user_services.add_from_env()
    except ValueError as exc:
        print(f"roboinfant {name}: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    added = user_services.ADDED.get(name)
    if added is None:
        print(f"roboinfant {name}: no such added service; {user_services.ENV} names "
              f"{', '.join(user_services.ADDED) or 'none'}", file=sys.stderr)
        return EXIT_CONFIG
    return run_service(name, added.config, lambda node, cfg: run_step(node, added.step(cfg)),
                       rest)


if __name__ == "__main__":
    sys.exit(main())

"""python -m roboinfant.arbiter"""

import sys

from roboinfant.arbiter.core import ArbiterConfig
from roboinfant.arbiter.node import setup
from roboinfant.runtime.service import run_service


def main(argv: list[str] | None = None) -> int:
    """Run the arbiter service."""
    return run_service("arbiter", ArbiterConfig, setup, argv)


if __name__ == "__main__":
    sys.exit(main())

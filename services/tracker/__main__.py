"""python -m roboinfant.tracker"""

import sys

from roboinfant.runtime.service import run_service
from roboinfant.tracker.core import TrackerConfig
from roboinfant.tracker.node import setup, warm


def main(argv: list[str] | None = None) -> int:
    """Run the tracker service."""
    return run_service("tracker", TrackerConfig, setup, argv, warm=warm)


if __name__ == "__main__":
    sys.exit(main())

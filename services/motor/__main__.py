"""python -m roboinfant.motor"""

import sys

from roboinfant.motor.core import MotorConfig
from roboinfant.motor.node import setup
from roboinfant.runtime.service import run_service


def main(argv: list[str] | None = None) -> int:
    """Run the motor service."""
    return run_service("motor", MotorConfig, setup, argv)


if __name__ == "__main__":
    sys.exit(main())

"""python -m roboinfant.world_sim"""

import sys

from roboinfant.runtime.service import run_service
from roboinfant.world_sim.node import setup, warm
from roboinfant.world_sim.settings import WorldSimConfig


def main(argv: list[str] | None = None) -> int:
    """Run the world simulator service."""
    return run_service("world_sim", WorldSimConfig, setup, argv, tick_period=0.005,
                       warm=warm)


if __name__ == "__main__":
    sys.exit(main())

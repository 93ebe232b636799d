"""python -m roboinfant.camera"""

import sys

from roboinfant.camera.core import CameraConfig
from roboinfant.camera.node import setup
from roboinfant.runtime.service import run_service


def main(argv: list[str] | None = None) -> int:
    """Run the camera service, in world_sim's place on the bus (its identity and stream)."""
    return run_service("camera", CameraConfig, setup, argv, stands_in="world_sim")


if __name__ == "__main__":
    sys.exit(main())

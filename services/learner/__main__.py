"""python -m roboinfant.learner"""

import sys

from roboinfant.learner.node import setup, warm
from roboinfant.learner.settings import LearnerConfig
from roboinfant.runtime.service import run_service


def main(argv: list[str] | None = None) -> int:
    """Run the learner service."""
    return run_service("learner", LearnerConfig, setup, argv, warm=warm)


if __name__ == "__main__":
    sys.exit(main())

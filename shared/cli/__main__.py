"""`python -m roboinfant.cli`."""

import sys

from roboinfant.cli import main

sys.exit(main())

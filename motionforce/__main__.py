"""``python -m motionforce``: run the command-line interface (:mod:`motionforce.apps.cli`)."""

import sys

from .apps.cli import main

if __name__ == "__main__":
    sys.exit(main())

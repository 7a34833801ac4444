"""``python -m motionforce``: run the command-line interface (:mod:`motionforce.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())

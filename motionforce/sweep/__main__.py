"""``python -m motionforce.sweep STUDY.toml --workers N [--scheduler ADDR] --out DIR``."""

import sys

from .cli import main

sys.exit(main())

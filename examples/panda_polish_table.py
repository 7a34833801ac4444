"""The Panda polishing a table: a circle on a horizontal plane at 0.2 m/s with 10 N.

The Panda (fingers locked, 7 joints) presses its hand on the plane through the hand's
position at the reference posture, normal ``+z``, and follows a circle of radius 0.1 m at
0.2 m/s cruise speed (trapezoidal time scaling), hand axis along the inward normal; the
pressing force ramps to 10 N in 0.1 s. The joint reference comes from
:class:`motionforce.task_space.TaskReference`, the controller is eqn 4.24 with a triple
pole at -20 (1/s) and ``K_F = 0.5``. The set-up is
:func:`motionforce.scenarios.build_panda_polish_table` (the same code runs
``motionforce example panda_polish_table``); the table printed gives the task-space
position and orientation errors and the force error after the transient.

Run::

    python examples/panda_polish_table.py --no-show
    python examples/panda_polish_table.py --mode sampled --wrench-filter --out out/polish
"""

from __future__ import annotations

import sys

from motionforce import scenarios

NAME = "panda_polish_table"


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run, print the figures; show the plots unless ``--no-show``."""
    args = scenarios.script_parser(NAME).parse_args(argv)
    return scenarios.run_script(NAME, args)


if __name__ == "__main__":
    sys.exit(main())

"""The Panda polishing a plane that oscillates 2 cm at 0.5 Hz along its normal, 10 N.

The surface is ``Moving(Plane(p_ref, +z), Oscillation(+z, 0.02, 2 pi 0.5))`` (eqn 3.1'):
the controller uses the moving-surface terms of eqn 16' (``gbar`` and the time terms of
the drift), so the motion error still follows the LTI law of eqn 4.20. The circle
(radius 0.1 m, 0.2 m/s cruise) is given in the plane's own frame, so in the world the
hand rides up and down with the plane while circling. On a moving surface the reference
is defined only while the path is followed: ``--t-final`` may not exceed its duration
(4.19 s). The set-up is :func:`motionforce.scenarios.build_panda_moving_plane` (the same
code runs ``motionforce example panda_moving_plane``).

Run::

    python examples/panda_moving_plane.py --no-show
    python examples/panda_moving_plane.py --mode sampled --out out/moving --no-show
"""

from __future__ import annotations

import sys

from motionforce import scenarios

NAME = "panda_moving_plane"


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run, print the figures; show the plots unless ``--no-show``."""
    args = scenarios.script_parser(NAME).parse_args(argv)
    return scenarios.run_script(NAME, args)


if __name__ == "__main__":
    sys.exit(main())

"""The UR5 tracing a latitude circle on a ball of radius 0.3 m with 15 N.

The ball (axis ``+z``) is placed so that the latitude circle 30 degrees from its top
starts at the tool point of a comfortable elbow-up posture
(:data:`motionforce.scenarios.UR5_POSTURE`; the UR5's own reference, all zeros, is the
stretched-arm singularity). ``tool0``'s z axis points at the centre along the whole
circle (radius 0.15 m, 0.2 m/s cruise); the force presses 15 N into the ball. The set-up
is :func:`motionforce.scenarios.build_ur5_sphere_latitude` (the same code runs
``motionforce example ur5_sphere_latitude``).

Run::

    python examples/ur5_sphere_latitude.py --no-show
    python examples/ur5_sphere_latitude.py --mode sampled --t-final 2 --no-show
"""

from __future__ import annotations

import sys

from motionforce import scenarios

NAME = "ur5_sphere_latitude"


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run, print the figures; show the plots unless ``--no-show``."""
    args = scenarios.script_parser(NAME).parse_args(argv)
    return scenarios.run_script(NAME, args)


if __name__ == "__main__":
    sys.exit(main())

"""The UR5 wiping a table with a flat tool face: 15 N and zero tilt moments (m = 3).

:class:`motionforce.constraints.FlatFaceOnPlane` keeps the face on the table (one normal
distance row) and flat (two tilt rows: ``tool0``'s z axis along ``-z``), so the arm has
``l = 3`` free coordinates (the two in-plane translations and the spin). The desired
wrench ``ConstraintForce([15, 0, 0])`` presses 15 N and asks for zero moments about the
tilt axes: the face presses evenly. The default path is a smooth figure eight (0.2 m wide,
6 s, quintic scaling); ``--path raster`` runs a 3-stroke raster at 0.15 m/s instead,
whose curvature jumps at the stroke ends (a C1 reference: a fixed-step RK4 step across a
jump leaves a small transient, a few micrometres at 1 ms). The set-up is
:func:`motionforce.scenarios.build_ur5_flat_face` (the same code runs
``motionforce example ur5_flat_face``).

Run::

    python examples/ur5_flat_face.py --no-show
    python examples/ur5_flat_face.py --path raster --mode sampled --no-show
"""

from __future__ import annotations

import sys

from motionforce import scenarios

NAME = "ur5_flat_face"


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run, print the figures; show the plots unless ``--no-show``."""
    parser = scenarios.script_parser(NAME)
    parser.add_argument(
        "--path",
        choices=("figure_eight", "raster"),
        default="figure_eight",
        help="the wiping path (default: figure_eight)",
    )
    args = parser.parse_args(argv)
    return scenarios.run_script(scenarios.build_ur5_flat_face(path=args.path), args)


if __name__ == "__main__":
    sys.exit(main())

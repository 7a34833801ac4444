"""Your own surface on your own robot: a sine-wave floor under a 6-joint URDF arm, 10 N.

Everything here is user-written: the robot is literal URDF XML
(:data:`motionforce.scenarios.SPATIAL_ARM_URDF`, a base yaw, two pitches and a
roll-pitch-roll wrist), and the surface is the floor ``z = z0 + a sin(k x)``
(``a = 2 cm``, ``k = 15 rad/m``) written as a
:class:`motionforce.constraints.FunctionConstraint` by
:func:`motionforce.scenarios.sine_floor`::

    h(p) = p_z - z0 - a sin(k p_x)             (m, positive above the floor)
    G    = [-a k cos(k x), 0, 1, 0, 0, 0]      (along the twist [pdot; omega])
    drift = a k^2 sin(k x) pdot_x^2            (d^2 h / ds^2 along the twist)

with those analytic derivatives, or with ``--numerical`` FunctionConstraint's own finite
differences. The path is a circle of radius 8 cm in ``x-y`` lifted onto the floor, run in
4 s (quintic scaling) with the tool axis along the floor's normal, which tilts with the
slope (up to 17 degrees). The same code runs ``motionforce example custom_surface``.

Run::

    python examples/custom_surface.py --no-show
    python examples/custom_surface.py --numerical --mode sampled --no-show
"""

from __future__ import annotations

import sys

from motionforce import scenarios

NAME = "custom_surface"


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run, print the figures; show the plots unless ``--no-show``."""
    parser = scenarios.script_parser(NAME)
    parser.add_argument(
        "--numerical",
        action="store_true",
        help="let FunctionConstraint differentiate h numerically (no analytic G, drift)",
    )
    args = parser.parse_args(argv)
    scenario = scenarios.build_custom_surface(numerical_derivatives=args.numerical)
    return scenarios.run_script(scenario, args)


if __name__ == "__main__":
    sys.exit(main())

"""Conventions used everywhere in motionforce (documented once, here).

Units
    SI throughout: metres, radians, seconds, kilograms, newtons, newton-metres.

Twists and wrenches
    Stacked ``[linear; angular]``: a twist is ``nu = [pdot; omega]`` (m/s, rad/s), a wrench
    is ``[force; torque]`` (N, N m).

Frame of end-effector quantities
    End-effector twists, Jacobians, accelerations and wrenches are expressed in Pinocchio's
    ``LOCAL_WORLD_ALIGNED`` frame: origin at the end-effector frame, axes parallel to the
    world axes. So ``nu = J_E qd`` gives the velocity of the end-effector origin and the
    angular velocity, both in world axes, and ``tau = J_E' omega`` maps a wrench applied
    at the end-effector origin (world axes) to joint torques (eqn 2.6).

Accelerations
    ``nudot = J_E qdd + Jdot_E qd`` is the *classical* acceleration of the end-effector:
    the second time derivative of its origin's position and the derivative of its angular
    velocity. ``Jdot_E qd`` (the "drift") is Pinocchio's ``getFrameClassicalAcceleration``
    at zero joint acceleration, not the spatial acceleration.

Workspace
    The paper's workspace coordinates ``chi`` are a subset of the six pose coordinates
    chosen per robot (``Robot(..., workspace="xy")`` for a planar arm): the workspace rows
    of ``J_E``, of twists and of wrenches are those components, in the order
    ``x, y, z, rx, ry, rz``.

Contact wrench sign
    ``omega_c`` is the wrench the end-effector exerts ON the surface (the paper's sign,
    eqns 2.8-2.9): ``tau = D qdd + H + J_E' omega_c``. The surface pushes back on the robot
    with ``-omega_c``. A force/torque sensor's reading must be converted to this sign once,
    at the boundary.

Configurations
    Configurations are combined with ``pinocchio.integrate`` / ``pinocchio.difference``,
    never with ``+``/``-``, so continuous joints (``nq != nv``) work.

Equation numbers
    ``(eqn 4.24)`` refers to the paper's Section 4, equation 24; primes (``3.7''``) are the
    paper's moving-surface variants (Remark 4.2). The documentation's method page
    (``docs/method.md``, section "The corrected equations") lists the corrected forms of
    the equations the OCR copy damaged.
"""

from __future__ import annotations

#: Names of the six pose coordinates, in the order of twist/wrench components.
AXES: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")

__all__ = ["AXES"]

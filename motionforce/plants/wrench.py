"""The contact wrench MuJoCo measures, in the package's convention (written once, here).

MuJoCo reports each contact ``i`` in its contact frame ``C_i`` (``data.contact[i].frame``,
rows: the normal, which points from ``geom1`` to ``geom2``, then two tangents) at the point
``c_i`` (``data.contact[i].pos``, world frame). :func:`mujoco.mj_contactForce` gives the
force and torque ``[f; t]`` that ``geom1`` exerts on ``geom2`` in that frame (a pressing
contact has ``f[0] > 0``: it pushes ``geom2`` along the normal, away from ``geom1``).

The package's ``omega_c`` (:mod:`motionforce.conventions`) is the wrench the end-effector
exerts ON the surface, at the end-effector frame origin ``p``, in world axes
(``LOCAL_WORLD_ALIGNED``), ``[force; torque]``. For the contacts of the tool geom,
with ``s_i = +1`` when the tool is ``geom1`` and ``-1`` when it is ``geom2``::

    F     = sum_i s_i C_i' f_i                       (N, world axes)
    tau_p = sum_i s_i (C_i' t_i + (c_i - p) x C_i' f_i)   (N m, about p, world axes)

``omega_c = [F; tau_p]``; the surface pushes the robot with ``-omega_c``, so the joint
torques the contact takes are ``-J6' omega_c`` (``qfrc_constraint = -J6' omega_c`` for a
robot whose only constraint is this contact, the check of the tests).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import mujoco  # type: ignore[import-untyped,import-not-found,unused-ignore]
import numpy as np

from .._validation import FloatArray

__all__ = ["ContactReading", "contact_wrench"]


class ContactReading(NamedTuple):
    """The tool's contacts at one instant.

    Fields:

    - ``wrench``: ``omega_c`` (6,), ``[force (N); torque (N m)]`` the end-effector exerts
      on the surface, at its frame origin, world axes.
    - ``active``: number of acting contacts (penetration ``> 0``).
    - ``penetration``: deepest penetration of the tool into the surface, m (``-dist``;
      ``-inf`` when there is no contact: MuJoCo detects contacts only when the geoms
      touch, the pair having no margin).
    """

    wrench: FloatArray
    active: int
    penetration: float


def contact_wrench(
    model: Any, data: Any, tool_geom: int, ee_position: FloatArray
) -> ContactReading:
    """Sum the contacts of ``tool_geom`` into ``omega_c`` (see the module docstring).

    Args:
        model, data: ``mujoco.MjModel`` / ``mujoco.MjData`` after ``mj_forward`` (or a
            step: the contacts then belong to the start of that step).
        tool_geom: id of the tool geom.
        ee_position: end-effector frame origin ``p`` (3,), world frame, m.

    Returns:
        :class:`ContactReading`.
    """
    wrench = np.zeros(6)
    f6 = np.zeros(6)
    active = 0
    deepest = -np.inf
    p = np.asarray(ee_position, dtype=float)
    for i in range(data.ncon):
        con = data.contact[i]
        if con.geom1 == tool_geom:
            sign = 1.0
        elif con.geom2 == tool_geom:
            sign = -1.0
        else:
            continue
        deepest = max(deepest, -float(con.dist))
        if con.efc_address < 0:  # pragma: no cover - excluded by the solver
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        C = con.frame.reshape(3, 3)  # rows: normal, tangent 1, tangent 2 (world axes)
        force = sign * (C.T @ f6[:3])
        torque = sign * (C.T @ f6[3:])
        arm = con.pos - p
        wrench[:3] += force
        wrench[3:] += torque + np.cross(arm, force)
        if f6[0] > 0.0:
            active += 1
    return ContactReading(wrench=wrench, active=active, penetration=deepest)

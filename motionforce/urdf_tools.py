"""Generators of small URDF models (planar N-link arms) built with :mod:`yourdfpy`.

The paper's example arm (Section 5, Craig's model) is ``planar_arm_urdf(2)``: two links
of length ``l = 1`` m rotating about ``z`` in the x-y plane, point masses of 1 kg at the
distal end of each link, and an end-effector frame ``ee`` at the tip. The shipped file
``urdf/planar_2dof.urdf`` is this generator's output.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import yourdfpy
from lxml import etree

from .errors import RobotModelError

__all__ = ["planar_arm_urdf"]

_POINT_MASS_INERTIA = 0.0  # Craig's model: point masses, no rotational inertia


def _origin(x: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[0, 3] = x
    return T


def planar_arm_urdf(
    n: int = 2,
    lengths: float | Sequence[float] = 1.0,
    masses: float | Sequence[float] = 1.0,
    *,
    name: str | None = None,
    joint_type: str = "revolute",
    position_limit: float = np.pi,
    velocity_limit: float = 10.0,
    effort_limit: float = 1000.0,
    link_radius: float = 0.02,
) -> str:
    """URDF text of a planar arm of ``n`` revolute joints about ``z`` (x-y plane).

    Link ``i`` has length ``lengths[i]`` (m) along its local ``x`` axis and a point mass
    ``masses[i]`` (kg) at its distal end. Joint ``i`` is named ``joint{i+1}``, link
    ``link{i+1}``; the end-effector frame ``ee`` sits at the tip of the last link. All joint
    positions zero means the arm is stretched along world ``x``.

    Args:
        n: number of links (>= 1).
        lengths: one length for all links or one per link, m, > 0.
        masses: one mass for all links or one per link, kg, > 0.
        name: robot name (default ``planar_{n}dof``).
        joint_type: ``"revolute"`` (limits ``+-position_limit``) or ``"continuous"``
            (no position limit; Pinocchio then uses ``nq = 2 n``, ``nv = n``).
        position_limit: rad, for revolute joints.
        velocity_limit: rad/s.
        effort_limit: N m.
        link_radius: m, radius of the cylinders drawn for the links (visual and collision
            geometry only; the dynamics use point masses).

    Returns:
        The URDF as a string.

    Raises:
        RobotModelError: for a non-positive ``n``, length or mass, or an unknown joint type.
    """
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
        raise RobotModelError(f"n must be a positive integer number of links, got {n!r}.")
    for label, value in (("lengths", lengths), ("masses", masses)):
        kind = np.asarray(value, dtype=object if np.ndim(value) else None).dtype.kind
        if (
            isinstance(value, (str, bool))
            or (kind not in "iufO")
            or (
                kind == "O"
                and not all(
                    isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)
                    for x in np.asarray(value, dtype=object).reshape(-1)
                )
            )
        ):
            raise RobotModelError(
                f"{label} must be a positive number or a sequence of {n} positive numbers, got "
                f"{value!r}."
            )
    L = (
        np.broadcast_to(np.asarray(lengths, dtype=float), (n,))
        if np.ndim(lengths) == 0
        else np.asarray(lengths, dtype=float)
    )
    mass = (
        np.broadcast_to(np.asarray(masses, dtype=float), (n,))
        if np.ndim(masses) == 0
        else np.asarray(masses, dtype=float)
    )
    for label, arr, unit in (("lengths", L, "m"), ("masses", mass, "kg")):
        if arr.shape != (n,):
            raise RobotModelError(
                f"{label} must be a scalar or a sequence of {n} values, got shape {arr.shape}."
            )
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise RobotModelError(
                f"{label} must all be positive and finite ({unit}), got {arr.tolist()}."
            )
    if joint_type not in ("revolute", "continuous"):
        raise RobotModelError(f"joint_type must be 'revolute' or 'continuous', got {joint_type!r}.")

    links = [yourdfpy.Link(name="base_link")]
    joints = []
    parent = "base_link"
    for i in range(n):
        link_name = f"link{i + 1}"
        inertial = yourdfpy.Inertial(
            origin=_origin(float(L[i])),
            mass=float(mass[i]),
            inertia=np.eye(3) * _POINT_MASS_INERTIA,
        )
        body = yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=link_radius, length=float(L[i])))
        along_x = np.array(
            [
                [0.0, 0.0, 1.0, L[i] / 2],
                [0.0, 1.0, 0.0, 0.0],
                [-1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        links.append(
            yourdfpy.Link(
                name=link_name,
                inertial=inertial,
                visuals=[
                    yourdfpy.Visual(name=f"{link_name}_visual", origin=along_x, geometry=body)
                ],
                collisions=[
                    yourdfpy.Collision(name=f"{link_name}_collision", origin=along_x, geometry=body)
                ],
            )
        )
        limit = yourdfpy.Limit(
            effort=effort_limit,
            velocity=velocity_limit,
            lower=-position_limit if joint_type == "revolute" else None,
            upper=position_limit if joint_type == "revolute" else None,
        )
        joints.append(
            yourdfpy.Joint(
                name=f"joint{i + 1}",
                type=joint_type,
                parent=parent,
                child=link_name,
                origin=_origin(0.0 if i == 0 else float(L[i - 1])),
                axis=np.array([0.0, 0.0, 1.0]),
                limit=limit,
            )
        )
        parent = link_name
    links.append(yourdfpy.Link(name="ee"))
    joints.append(
        yourdfpy.Joint(
            name="ee_joint", type="fixed", parent=parent, child="ee", origin=_origin(float(L[-1]))
        )
    )
    robot = yourdfpy.Robot(name=name or f"planar_{n}dof", links=links, joints=joints)
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    element = urdf.write_xml()  # lxml tree; yourdfpy's write_xml_string drops keyword options
    return str(etree.tostring(element, pretty_print=True, encoding="unicode"))

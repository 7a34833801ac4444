"""An MJCF (MuJoCo XML) model generated from a :class:`~motionforce.Robot` and a constraint.

The model is written from the Pinocchio model itself, not from the URDF, so it is exactly
the model the controller uses (locked joints are already gone, fixed links already merged):

* one body per Pinocchio joint, placed at ``model.jointPlacements`` (the joint frame), with
  a hinge or slide joint on the joint's axis, its position limits and armature, and an
  explicit ``<inertial>`` (mass, centre of mass and ``fullinertia`` in the joint frame);
  ``compiler inertiafromgeom="false"`` so that no geom adds mass;
* a fixed base (no free joint) and the model's gravity;
* a site per Pinocchio frame (``OP_FRAME`` and ``BODY``), and the site ``mf_ee`` at the
  end-effector frame;
* the tool contact geom ``mf_tool`` at the end-effector frame: a sphere
  (:class:`ToolSphere`) centred on the frame origin, or a box (:class:`ToolFace`) whose face
  contains the origin, normal to the tool axis;
* the surface geoms of the constraint (see :func:`build_mjcf`) and one explicit contact
  ``<pair>`` per surface geom, the only contacts of the model (every geom has
  ``contype = conaffinity = 0``).

**Tool offset.** The controller's constraint ``h(chi, t) = 0`` is written on the
end-effector origin. The MuJoCo surface is placed so that ``h = 0`` is the tool *touching*
it: for a :class:`ToolSphere` of radius ``r`` centred on the origin, the geom is the
constraint surface moved by ``r`` against its outward normal (a ``Plane`` constraint
through ``p0`` with normal ``n`` gives the MuJoCo plane through ``p0 - r n``; a
``Sphere``/``Cylinder`` of radius ``R`` gives a geom of radius ``R - r``). For a
:class:`ToolFace` the offset is zero (the face contains the origin). So ``-h`` is the
penetration of the tool into the geom (m), and MuJoCo's stiff contact holds it at
micrometres (measured: README, "On an independent engine (MuJoCo)").

Frames and units follow :mod:`motionforce.conventions`. Meshes are not exported (MuJoCo
cannot read the ``.dae`` files of example-robot-data, and they do not change the
dynamics); views use the Pinocchio geometry through :mod:`motionforce.viz`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..constraints import (
    AxisAlignment,
    Circle,
    Constraint,
    Cylinder,
    FixedOrientation,
    FunctionConstraint,
    Moving,
    Plane,
    Sphere,
    Stack,
    SymbolicConstraint,
)
from ..constraints.motion import RigidMotion
from ..errors import PlantModelError, PlantOptionError
from ..robot import Robot
from ._xml import num, positive, vec
from .contact import ContactSettings, HeightField, Tool, ToolFace, ToolSphere

__all__ = ["JointMap", "MjcfModel", "build_mjcf"]

#: MuJoCo names of the generated elements.
EE_SITE = "mf_ee"
TOOL_GEOM = "mf_tool"
SURFACE_BODY = "mf_surface"
#: Smallest principal inertia written (kg m^2): MuJoCo rejects zero ones (point masses).
#: It changes ``M`` by at most this much (1e-12 relative for a 1 kg m^2 arm).
MIN_INERTIA = 1e-12
_HINGES = {"JointModelRX": (1, 0, 0), "JointModelRY": (0, 1, 0), "JointModelRZ": (0, 0, 1)}
_SLIDES = {"JointModelPX": (1, 0, 0), "JointModelPY": (0, 1, 0), "JointModelPZ": (0, 0, 1)}
_UNBOUNDED = {
    "JointModelRUBX": (1, 0, 0),
    "JointModelRUBY": (0, 1, 0),
    "JointModelRUBZ": (0, 0, 1),
}


def _quat(R: FloatArray) -> FloatArray:
    """MuJoCo quaternion ``(w, x, y, z)`` of a rotation matrix."""
    c = pin.Quaternion(np.asarray(R, dtype=float)).coeffs()  # (x, y, z, w)
    return np.array([c[3], c[0], c[1], c[2]])


# ---------------------------------------------------------------------------- the model
@dataclass(frozen=True)
class JointMap:
    """How a Pinocchio configuration maps to MuJoCo's ``qpos`` (robot joints only).

    ``qpos`` of a hinge or slide is the joint coordinate; a Pinocchio unbounded revolute
    joint (``nq = 2``: ``cos, sin``) is one MuJoCo hinge angle. The robot's joints are the
    first ``nv`` MuJoCo dofs (and the first ``nq_mujoco`` entries of ``qpos``).

    Attributes:
        nq: Pinocchio ``nq``; nv: ``nv`` (both engines); identity: ``nq == nv``.
        unbounded: ``(idx_q, idx_v)`` of the unbounded revolute joints.
    """

    nq: int
    nv: int
    unbounded: tuple[tuple[int, int], ...] = ()

    @property
    def identity(self) -> bool:
        return not self.unbounded

    def to_mujoco(self, q: FloatArray) -> FloatArray:
        """MuJoCo ``qpos`` (nv,) of a Pinocchio configuration ``q`` (nq,)."""
        if self.identity:
            return np.array(q, dtype=float)
        out = np.zeros(self.nv)
        iq = iv = 0
        unb = dict(self.unbounded)
        while iv < self.nv:
            if iq in unb:
                out[iv] = math.atan2(q[iq + 1], q[iq])
                iq += 2
            else:
                out[iv] = q[iq]
                iq += 1
            iv += 1
        return out

    def to_pinocchio(self, qpos: FloatArray) -> FloatArray:
        """Pinocchio ``q`` (nq,) of MuJoCo's robot ``qpos`` (nv,)."""
        if self.identity:
            return np.array(qpos[: self.nv], dtype=float)
        out = np.zeros(self.nq)
        iq = 0
        starts = {iv for _, iv in self.unbounded}
        for iv in range(self.nv):
            if iv in starts:
                out[iq], out[iq + 1] = math.cos(qpos[iv]), math.sin(qpos[iv])
                iq += 2
            else:
                out[iq] = qpos[iv]
                iq += 1
        return out


@dataclass(frozen=True)
class MjcfModel:
    """The generated MJCF and where things are in it.

    Attributes:
        xml: the MJCF document.
        joints: MuJoCo joint names of the robot, in Pinocchio's velocity order.
        joint_map: Pinocchio ``q`` <-> MuJoCo ``qpos``.
        tool: the tool geometry; tool_offset: its offset (m, see the module docstring).
        surface_geoms: names of the surface geoms (each in a ``<pair>`` with the tool).
        motion: the surface's rigid motion (``Moving`` constraints), else None; its body
            ``mf_surface`` then has the joints ``surface_joints`` (3 slides along world
            x, y, z and a ball), whose ``qpos``/``qvel`` the plant prescribes every step.
        surface_joints: names of those joints (empty for a fixed surface).
    """

    xml: str
    joints: tuple[str, ...]
    joint_map: JointMap
    tool: Tool
    tool_offset: float
    surface_geoms: tuple[str, ...]
    motion: RigidMotion | None = None
    surface_joints: tuple[str, ...] = field(default=())


@dataclass
class _Surface:
    geoms: list[str]  # geom elements without names (surface frame)
    assets: list[str]


def _plane_geoms(point: FloatArray, normal: FloatArray, d: float, shape: str, size: float) -> str:
    p = point - d * normal
    if shape == "plane":
        return (
            f'type="plane" size="{num(size)} {num(size)} {num(size / 20)}" pos="{vec(p)}" '
            f'zaxis="{vec(normal)}"'
        )
    half = 0.05
    return (
        f'type="box" size="{num(size)} {num(size)} {num(half)}" pos="{vec(p - half * normal)}" '
        f'zaxis="{vec(normal)}"'
    )


def _surface_of(
    c: Constraint,
    tool: Tool,
    shape: str,
    size: float,
    heightfield: HeightField | None,
) -> _Surface:
    d = tool.offset
    if isinstance(c, Stack):
        surface = [p for p in c.constraints if any(p.unilateral)]
        other = [p for p in c.constraints if not any(p.unilateral)]
        if len(surface) != 1:
            raise PlantModelError(
                f"{c!r} has {len(surface)} surface parts; the MuJoCo plant models one surface "
                "(one part with unilateral rows) plus orientation rows."
            )
        for o in other:
            if not isinstance(o, (AxisAlignment, FixedOrientation)):
                raise PlantModelError(
                    f"the MuJoCo plant cannot realise the constraint part {o!r}: it models "
                    "one surface plus AxisAlignment/FixedOrientation rows."
                )
            if not isinstance(tool, ToolFace):
                raise PlantModelError(
                    f"orientation rows ({o!r}) are held by a flat tool face in MuJoCo, not by a "
                    "sphere (a sphere contact carries no moment): pass tool=ToolFace(...)."
                )
            if isinstance(o, AxisAlignment) and not np.allclose(
                o.tool_axis, tool.unit_axis, atol=1e-9
            ):
                raise PlantModelError(
                    f"the ToolFace axis {tool.unit_axis.tolist()} differs from the constraint's "
                    f"tool_axis {o.tool_axis.tolist()}; pass ToolFace(axis=...) equal to it."
                )
        return _surface_of(surface[0], tool, shape, size, heightfield)
    if isinstance(c, Plane):
        return _Surface([_plane_geoms(c.point, c.normal, d, shape, size)], [])
    if isinstance(c, (Sphere, Cylinder, Circle)):
        side = c.side
        radius = float(c.radius)
        if side != "outside":
            raise PlantModelError(
                f"{c!r}: the MuJoCo plant models the outside of a {type(c).__name__} only "
                "(MuJoCo has no concave primitive); use side='outside' or the package's "
                "Simulator for the inside."
            )
        if radius <= d:
            raise PlantModelError(
                f"{c!r}: its radius {radius} m must exceed the tool offset {d} m (the geom "
                "radius is the constraint radius minus the tool radius)."
            )
        if isinstance(c, Sphere):
            return _Surface([f'type="sphere" size="{num(radius - d)}" pos="{vec(c.center)}"'], [])
        if isinstance(c, Cylinder):
            a, p = c.axis, c.point
        else:
            i, j = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[c.plane]
            k = 3 - i - j
            p = np.zeros(3)
            p[i], p[j] = c.center
            a = np.zeros(3)
            a[k] = 1.0
        # a long capsule: exact (analytic) sphere-capsule contact along the straight part
        return _Surface(
            [
                f'type="capsule" size="{num(radius - d)}" '
                f'fromto="{vec(p - size * a)} {vec(p + size * a)}"'
            ],
            [],
        )
    if isinstance(c, (FunctionConstraint, SymbolicConstraint)):
        if heightfield is None:
            raise PlantModelError(
                f"{c!r} is a user function: MuJoCo needs its geometry. If it is a height "
                "function h = z - f(x, y), pass heightfield=HeightField(f, x_range, y_range); "
                "other user surfaces are not supported by the MuJoCo plant."
            )
        return _heightfield_surface(c, heightfield, d)
    raise PlantModelError(
        f"the MuJoCo plant has no geometry for {type(c).__name__} ({c!r}); supported: Plane, "
        "Sphere, Cylinder and Circle (outside), FlatFaceOnPlane and Stacks of one surface with "
        "orientation rows, Moving of those, and FunctionConstraint or SymbolicConstraint with a "
        "HeightField."
    )


def _heightfield_surface(
    c: FunctionConstraint | SymbolicConstraint, hf: HeightField, d: float
) -> _Surface:
    x, y = hf.grid()
    Z = hf.sample(x, y)
    # the constraint must be this height function: check a sub-grid of points
    ii = np.linspace(0, y.size - 1, min(y.size, 7)).astype(int)
    jj = np.linspace(0, x.size - 1, min(x.size, 7)).astype(int)
    for i in ii:
        for j in jj:
            pl = pin.SE3(np.eye(3), np.array([x[j], y[i], Z[i, j]]))
            val = float(c.value(pl, 0.0)[0])
            g = c.jacobian(pl, 0.0)[0]
            if abs(val) > 1e-9 or g[2] <= 0.0:
                raise PlantModelError(
                    f"{c!r} is not the height field given: at (x, y) = ({x[j]:.4g}, {y[i]:.4g}) "
                    f"h(x, y, height(x, y)) = {val:.3g} m (expected 0) and dh/dz = {g[2]:.3g} "
                    "(expected > 0, free space above). Pass the height function of the constraint."
                )
    _, _, top = hf.solid_top(d)
    zmin, zmax = float(top.min()), float(top.max())
    span = max(zmax - zmin, 1e-9)
    # MJCF elevation rows run from +y to -y (row 0 at y max), columns from -x to +x
    elev = ((top - zmin) / span)[::-1]
    rx = 0.5 * (x[-1] - x[0])
    ry = 0.5 * (y[-1] - y[0])
    base = 0.05
    asset = (
        f'<hfield name="mf_hfield" nrow="{y.size}" ncol="{x.size}" '
        f'size="{num(rx)} {num(ry)} {num(span)} {num(base)}" elevation="{vec(elev)}"/>'
    )
    centre = np.array([0.5 * (x[0] + x[-1]), 0.5 * (y[0] + y[-1]), zmin])
    return _Surface([f'type="hfield" hfield="mf_hfield" pos="{vec(centre)}"'], [asset])


def _joint_xml(robot: Robot, jid: int, limits: bool, damping: bool) -> str:
    model = robot.model
    j = model.joints[jid]
    kind = j.shortname()
    name = quoteattr(model.names[jid])
    iq, iv = j.idx_q, j.idx_v
    extra = ""
    if model.armature[iv] != 0.0:
        extra += f' armature="{num(model.armature[iv])}"'
    if damping and model.damping[iv] != 0.0:
        extra += f' damping="{num(model.damping[iv])}"'
    lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
    rng = ""
    if limits and j.nq == 1 and math.isfinite(lo) and math.isfinite(hi) and -1e10 < lo < hi < 1e10:
        rng = f' range="{num(lo)} {num(hi)}"'
    if kind in _HINGES:
        return f'<joint name={name} type="hinge" axis="{vec(_HINGES[kind])}"{rng}{extra}/>'
    if kind in _SLIDES:
        return f'<joint name={name} type="slide" axis="{vec(_SLIDES[kind])}"{rng}{extra}/>'
    if kind in _UNBOUNDED:
        return f'<joint name={name} type="hinge" axis="{vec(_UNBOUNDED[kind])}"{extra}/>'
    if kind in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
        r = "" if "Unbounded" in kind else rng
        return f'<joint name={name} type="hinge" axis="{vec(j.extract().axis)}"{r}{extra}/>'
    if kind == "JointModelPrismaticUnaligned":
        return f'<joint name={name} type="slide" axis="{vec(j.extract().axis)}"{rng}{extra}/>'
    raise PlantModelError(
        f"joint {model.names[jid]!r} is a {kind}: the MuJoCo plant models revolute, "
        "continuous and prismatic joints. Lock the joint (locked_joints=...) or use the "
        "package's Simulator."
    )


def _inertial_xml(inertia: pin.Inertia) -> str:
    I = np.array(inertia.inertia, dtype=float)  # noqa: E741 - at the CoM, joint axes
    # MuJoCo needs positive eigenvalues: a point mass (zero inertia) gets MIN_INERTIA
    low = float(np.linalg.eigvalsh(I)[0])
    if low < MIN_INERTIA:
        I += (MIN_INERTIA - low) * np.eye(3)  # noqa: E741
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    return (
        f'<inertial pos="{vec(inertia.lever)}" mass="{num(inertia.mass)}" '
        f'fullinertia="{vec(full)}"/>'
    )


def _unique(name: str, used: set[str]) -> str:
    base, k = name, 1
    while name in used:
        k += 1
        name = f"{base}_{k}"
    used.add(name)
    return name


def build_mjcf(
    robot: Robot,
    constraint: Constraint | None = None,
    tool: Tool | None = None,
    *,
    contact: ContactSettings | None = None,
    timestep: float = 1e-3,
    integrator: str = "RK4",
    heightfield: HeightField | None = None,
    surface_shape: str = "plane",
    surface_size: float = 1.0,
    joint_limits: bool = True,
    joint_damping: bool = False,
    surface_mass: float = 1000.0,
) -> MjcfModel:
    """Generate the MJCF of ``robot`` with a tool and the surface of ``constraint``.

    Surfaces (each sits at the tool offset, see the module docstring):

    * ``Plane``: a MuJoCo ``plane`` (``surface_shape="plane"``) or the top face of a
      ``box`` (``"box"``) of half size ``surface_size`` (m) and half thickness 5 cm;
    * ``Sphere`` (outside): a ``sphere``; ``Cylinder`` and ``Circle`` (outside): a
      ``capsule`` of half length ``surface_size`` around the axis point (the contact is
      exact along the straight part); the insides (concave) are not supported;
    * ``Stack`` of one surface and ``AxisAlignment``/``FixedOrientation`` rows (e.g.
      ``FlatFaceOnPlane``): the surface, with a :class:`ToolFace` realising the tilts;
    * ``Moving(c, motion)``: the geoms of ``c`` on a body ``mf_surface`` of mass
      ``surface_mass`` (kg, gravity compensated) on 3 slides and a ball joint, which the
      plant drives along ``motion`` (qpos and qvel prescribed each step, and the motion's
      acceleration applied as a force, so that the body keeps to it within the step; not a
      mocap body, which makes a moving contact chatter); a moving plane is a box (MuJoCo
      allows planes only in static bodies);
    * ``FunctionConstraint`` or ``SymbolicConstraint`` with ``heightfield``: a MuJoCo height field
      (:class:`HeightField`); any other user function raises.

    Args:
        robot: the arm (its Pinocchio model is exported).
        constraint: the contact, or None for the arm alone.
        tool: :class:`ToolSphere` (default, radius 15 mm) or :class:`ToolFace`.
        contact: :class:`ContactSettings` of the tool/surface pairs.
        timestep: MuJoCo step, s. integrator: ``"Euler"``, ``"implicitfast"``,
            ``"implicit"`` or ``"RK4"`` (default: RK4 lowers the tracking floor).
        joint_limits: export the position limits (they act as MuJoCo limit constraints).
        joint_damping: export ``model.damping`` as MuJoCo joint damping (a passive torque
            the controller does not model); off by default.

    Raises:
        PlantModelError: an unsupported joint, surface or tool/constraint combination.
        PlantOptionError: a bad timestep, integrator or size.
    """
    if not isinstance(robot, Robot):
        raise PlantModelError(f"robot must be a motionforce.Robot, got {type(robot).__name__}.")
    tool = ToolSphere() if tool is None else tool
    if not isinstance(tool, (ToolSphere, ToolFace)):
        raise PlantModelError(
            f"tool must be ToolSphere(radius) or ToolFace(...), got {type(tool).__name__}."
        )
    contact = ContactSettings() if contact is None else contact
    if not isinstance(contact, ContactSettings):
        raise PlantOptionError(f"contact must be a ContactSettings, got {type(contact).__name__}.")
    timestep = positive(timestep, "timestep", "s", "e.g. 1e-3 or 5e-4.")
    if integrator not in ("Euler", "implicitfast", "implicit", "RK4"):
        raise PlantOptionError(
            f"integrator must be 'Euler', 'implicitfast', 'implicit' or 'RK4', got {integrator!r}."
        )
    if surface_shape not in ("plane", "box"):
        raise PlantOptionError(f"surface_shape must be 'plane' or 'box', got {surface_shape!r}.")
    surface_size = positive(surface_size, "surface_size", "m", "e.g. 1.0.")
    surface_mass = positive(surface_mass, "surface_mass", "kg", "e.g. 1000.")
    model = robot.model
    used: set[str] = {EE_SITE, TOOL_GEOM}
    children: dict[int, list[int]] = {}
    for jid in range(1, model.njoints):
        children.setdefault(int(model.parents[jid]), []).append(jid)
    sites: dict[int, list[str]] = {}
    for frame in model.frames:
        if frame.type not in (pin.FrameType.OP_FRAME, pin.FrameType.BODY):
            continue
        M = frame.placement
        sname = quoteattr(_unique(str(frame.name), used))
        sites.setdefault(int(frame.parentJoint), []).append(
            f'<site name={sname} pos="{vec(M.translation)}" quat="{vec(_quat(M.rotation))}" '
            'size="0.005"/>'
        )
    ee = model.frames[robot.ee_frame_id]
    ee_joint = int(ee.parentJoint)
    Mee = ee.placement
    tool_xml = _tool_xml(tool, Mee)
    sites.setdefault(ee_joint, []).append(
        f'<site name="{EE_SITE}" pos="{vec(Mee.translation)}" quat="{vec(_quat(Mee.rotation))}" '
        'size="0.006"/>'
    )
    sites[ee_joint].append(tool_xml)
    unbounded: list[tuple[int, int]] = []
    for jid in range(1, model.njoints):
        if model.joints[jid].shortname() in _UNBOUNDED or (
            model.joints[jid].shortname() == "JointModelRevoluteUnboundedUnaligned"
        ):
            unbounded.append((int(model.joints[jid].idx_q), int(model.joints[jid].idx_v)))

    def body(jid: int, indent: str) -> list[str]:
        M = model.jointPlacements[jid]
        bname = quoteattr(_unique(f"{model.names[jid]}_body", used))
        lines = [
            f'{indent}<body name={bname} pos="{vec(M.translation)}" '
            f'quat="{vec(_quat(M.rotation))}">',
            indent + "  " + _joint_xml(robot, jid, joint_limits, joint_damping),
            indent + "  " + _inertial_xml(model.inertias[jid]),
        ]
        lines += [indent + "  " + s for s in sites.get(jid, [])]
        for child in children.get(jid, []):
            lines += body(child, indent + "  ")
        lines.append(f"{indent}</body>")
        return lines

    world = [("    " + s) for s in sites.get(0, [])]
    for jid in children.get(0, []):
        world += body(jid, "    ")
    surface_geoms: list[str] = []
    assets: list[str] = []
    motion: RigidMotion | None = None
    surface_joints: tuple[str, ...] = ()
    if constraint is not None:
        if not isinstance(constraint, Constraint):
            raise PlantModelError(
                f"constraint must be a motionforce constraint, got {type(constraint).__name__}."
            )
        inner = constraint
        if isinstance(constraint, Moving):
            inner, motion = constraint.constraint, constraint.motion
            if isinstance(inner, Moving):
                raise PlantModelError(
                    f"{constraint!r}: a Moving of a Moving is not supported by the MuJoCo plant; "
                    "compose the two motions into one FunctionMotion."
                )
        # MuJoCo allows planes only in static bodies: a moving plane is a box's top face
        shape = "box" if motion is not None else surface_shape
        surf = _surface_of(inner, tool, shape, surface_size, heightfield)
        assets += surf.assets
        geom_lines = []
        for k, g in enumerate(surf.geoms):
            name = f"mf_surface_{k}"
            surface_geoms.append(name)
            geom_lines.append(
                f'<geom name="{name}" {g} contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>'
            )
        if motion is None:
            world += ["    " + g for g in geom_lines]
        else:
            surface_joints = tuple(f"{SURFACE_BODY}_{a}" for a in ("x", "y", "z", "rot"))
            inertia = surface_mass * 0.1
            world += [
                f'    <body name="{SURFACE_BODY}" gravcomp="1">',
                *(
                    f'      <joint name="{surface_joints[i]}" type="slide" axis="{a}"/>'
                    for i, a in enumerate(("1 0 0", "0 1 0", "0 0 1"))
                ),
                f'      <joint name="{surface_joints[3]}" type="ball"/>',
                f'      <inertial pos="0 0 0" mass="{num(surface_mass)}" '
                f'diaginertia="{num(inertia)} {num(inertia)} {num(inertia)}"/>',
                *("      " + g for g in geom_lines),
                "    </body>",
            ]
    pairs = [
        f'    <pair geom1="{TOOL_GEOM}" geom2="{g}" {contact.pair_attributes()}/>'
        for g in surface_geoms
    ]
    g = model.gravity.linear
    xml = "\n".join(
        [
            f"<mujoco model={quoteattr('motionforce_' + robot.name)}>",
            '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
            f'  <option timestep="{num(timestep)}" integrator="{integrator}" '
            f'gravity="{vec(g)}" cone="{contact.cone}"/>',
            "  <asset>",
            *("    " + a for a in assets),
            "  </asset>",
            "  <worldbody>",
            *world,
            "  </worldbody>",
            "  <contact>",
            *pairs,
            "  </contact>",
            "</mujoco>",
        ]
    )
    return MjcfModel(
        xml=xml,
        joints=tuple(str(model.names[j]) for j in range(1, model.njoints)),
        joint_map=JointMap(nq=robot.nq, nv=robot.nv, unbounded=tuple(unbounded)),
        tool=tool,
        tool_offset=tool.offset,
        surface_geoms=tuple(surface_geoms),
        motion=motion,
        surface_joints=surface_joints,
    )


def _tool_xml(tool: Tool, Mee: pin.SE3) -> str:
    """The tool geom in the end-effector's parent body (placement ``Mee`` of the frame)."""
    common = f'name="{TOOL_GEOM}" contype="0" conaffinity="0" rgba="0.9 0.4 0.1 1"'
    if isinstance(tool, ToolSphere):
        return (
            f'<geom {common} type="sphere" size="{num(tool.radius)}" pos="{vec(Mee.translation)}"/>'
        )
    a_local = tool.unit_axis
    R = np.asarray(Mee.rotation)
    a = R @ a_local  # in the parent body frame
    centre = np.asarray(Mee.translation) - tool.half_depth * a
    # box local z along the tool axis; local x/y: the frame's axes projected
    x_dir = R @ np.array([1.0, 0.0, 0.0])
    x_dir = x_dir - (x_dir @ a) * a
    if float(np.linalg.norm(x_dir)) < 1e-9:
        x_dir = R @ np.array([0.0, 1.0, 0.0])
        x_dir = x_dir - (x_dir @ a) * a
    x_dir /= np.linalg.norm(x_dir)
    y_dir = np.cross(a, x_dir)
    return (
        f'<geom {common} type="box" size="{num(tool.half_width)} {num(tool.half_length)} '
        f'{num(tool.half_depth)}" pos="{vec(centre)}" xyaxes="{vec(x_dir)} {vec(y_dir)}"/>'
    )

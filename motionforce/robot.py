"""A fixed-base manipulator on Pinocchio, and its per-step dynamic state (Section 2).

:class:`Robot` holds the kinematic/dynamic model (``pinocchio.Model``), the end-effector
frame and the workspace rows. :class:`RobotState` computes every Pinocchio term once per
:meth:`RobotState.update` and its attributes only read. Frames and signs follow
:mod:`motionforce.conventions`.
"""

from __future__ import annotations

import difflib
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ._validation import FloatArray, as_vector, both_finite
from .conventions import AXES
from .errors import (
    FloatingBaseError,
    FrameNotFoundError,
    RobotModelError,
    ShapeError,
    URDFNotFoundError,
    URDFParseError,
)

__all__ = ["Robot", "RobotState", "WorkspaceDynamics", "parse_workspace"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_F64 = np.dtype(np.float64)
_FLOATING_JOINTS = ("JointModelFreeFlyer", "JointModelPlanar")


def parse_workspace(workspace: str | Sequence[str] | None) -> tuple[str, ...]:
    """Normalise a workspace specification to a tuple of axis names from ``AXES``.

    ``None`` means the full pose ``("x", "y", "z", "rx", "ry", "rz")``. A string is read
    left to right as axis names (``"xy"``, ``"xyz"``, ``"xyrz"``); a sequence lists them.
    Axes are returned in the canonical order of :data:`motionforce.conventions.AXES`.

    Raises:
        RobotModelError: for an unknown or repeated axis, or an empty workspace.
    """
    if workspace is None:
        return AXES
    if isinstance(workspace, str):
        compact = workspace.replace(" ", "").replace(",", "").lower()
        tokens = re.findall(r"r?[xyz]", compact)
        if "".join(tokens) != compact:
            raise RobotModelError(
                f"workspace {workspace!r} is not a list of axes; use letters from "
                "'x y z rx ry rz', e.g. 'xy' for a planar arm or 'xyz' for position only."
            )
    else:
        tokens = [str(a).lower() for a in workspace]
    unknown = [a for a in tokens if a not in AXES]
    if unknown:
        raise RobotModelError(f"workspace axes {unknown} are unknown; choose from {list(AXES)}.")
    if len(set(tokens)) != len(tokens) or not tokens:
        raise RobotModelError(
            f"workspace {workspace!r} must name each axis at most once and at least one axis."
        )
    return tuple(a for a in AXES if a in tokens)


def _closest(name: str, candidates: Sequence[str], n: int = 5) -> list[str]:
    close = difflib.get_close_matches(name, candidates, n=n, cutoff=0.3)
    return close or list(candidates)[:n]


@dataclass(frozen=True)
class _Source:
    """Where the model came from, kept so that geometry can be loaded later for views."""

    urdf_path: str | None = None
    urdf_string: str | None = None
    package_dirs: tuple[str, ...] = ()
    locked_joint_names: tuple[str, ...] = ()
    locked_positions: FloatArray | None = None  # full-model configuration used to lock


@dataclass(frozen=True)
class WorkspaceDynamics:
    """Workspace dynamics ``omega = M nudot + V`` (eqns 2.2-2.4).

    Attributes:
        M: ``J_E^-T D J_E^-1``, workspace inertia (kg, kg m^2 blocks), shape (k, k).
        V: ``J_E^-T (H - D J_E^-1 Jdot_E qd)``, shape (k,), N / N m.
    """

    M: FloatArray
    V: FloatArray


class Robot:
    """A fixed-base manipulator: a Pinocchio model, an end-effector frame and a workspace.

    Build one with :meth:`from_urdf`, :meth:`from_example` or :meth:`from_model`. Only the
    kinematic/dynamic model is loaded; meshes are read by :meth:`geometry_model` when a
    view asks for them.

    Args:
        model: a fixed-base ``pinocchio.Model`` (it is used as given, not copied).
        ee_frame: name of the end-effector frame.
        workspace: the workspace coordinates ``chi`` (see :func:`parse_workspace`).
        gravity: world gravity vector (m/s^2); ``None`` keeps the model's.
        q_ref: a reference configuration (default: ``pinocchio.neutral``).
        name: a label for messages and views.

    Raises:
        FloatingBaseError: if the model has a free-flyer or planar joint.
        FrameNotFoundError: if ``ee_frame`` is not a frame of the model.
    """

    def __init__(
        self,
        model: pin.Model,
        ee_frame: str,
        *,
        workspace: str | Sequence[str] | None = None,
        gravity: Sequence[float] | None = None,
        q_ref: Sequence[float] | FloatArray | None = None,
        name: str | None = None,
        _source: _Source | None = None,
    ) -> None:
        if not isinstance(model, pin.Model):
            raise RobotModelError(
                f"model must be a pinocchio.Model, got {type(model).__name__}; "
                "use Robot.from_urdf or Robot.from_example to load a file."
            )
        for jid in range(1, model.njoints):
            kind = model.joints[jid].shortname()
            if kind in _FLOATING_JOINTS:
                raise FloatingBaseError(
                    f"joint {model.names[jid]!r} is a {kind}: motionforce controls fixed-base "
                    "arms only. Load the URDF without a root joint (the base then stays fixed), "
                    "or lock the base joint with locked_joints."
                )
        if model.nv == 0:
            raise RobotModelError(
                f"the model {name or model.name or 'robot'!r} has no degrees of freedom to "
                f"control (nv = {model.nv}): every joint is fixed or locked. Load a model with "
                "moving joints, or lock fewer joints (locked_joints=...)."
            )
        self._model = model
        self._name = name or model.name or "robot"
        self._source = _source or _Source()
        if gravity is not None:
            model.gravity.linear = as_vector(gravity, 3, "gravity")
        frame_names = [f.name for f in model.frames]
        if not isinstance(ee_frame, str) or not model.existFrame(ee_frame):
            raise FrameNotFoundError(
                f"end-effector frame {ee_frame!r} is not in model {self._name!r}; closest frame "
                f"names: {_closest(str(ee_frame), frame_names)}. Pass one of them as ee_frame."
            )
        self._ee_frame = ee_frame
        self._ee_frame_id = int(model.getFrameId(ee_frame))
        self._workspace = parse_workspace(workspace)
        self._rows = np.array([AXES.index(a) for a in self._workspace], dtype=np.intp)
        self._q_ref = (
            pin.neutral(model) if q_ref is None else as_vector(q_ref, model.nq, "q_ref").copy()
        )
        self._geometry: dict[str, Any] = {}

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_urdf(
        cls,
        urdf: str | os.PathLike[str],
        ee_frame: str,
        *,
        workspace: str | Sequence[str] | None = None,
        gravity: Sequence[float] | None = None,
        locked_joints: Mapping[str, float] | Sequence[str] = (),
        package_dirs: Sequence[str] = (),
        name: str | None = None,
    ) -> Robot:
        """Load a URDF file path or a URDF string (text containing ``<robot``).

        Args:
            urdf: path to a ``.urdf`` file, or the URDF text itself.
            ee_frame: end-effector frame name (a link or joint name of the URDF).
            workspace: workspace axes, e.g. ``"xy"`` (default: full 6-D pose).
            gravity: world gravity (m/s^2), e.g. ``(0, -9.81, 0)`` for the paper's arm.
            locked_joints: joints to lock, building a reduced model: a mapping
                ``{name: position}`` (rad or m) or a sequence of names locked at the
                reference configuration.
            package_dirs: folders searched for ``package://`` meshes (views only).
            name: label (default: the URDF's robot name).

        Raises:
            URDFNotFoundError: the path does not exist.
            URDFParseError: Pinocchio cannot parse the URDF.
        """
        text = str(urdf)
        if isinstance(urdf, str) and "<robot" in urdf:
            try:
                model = pin.buildModelFromXML(urdf)
            except (RuntimeError, ValueError) as exc:
                raise URDFParseError(
                    f"could not parse the URDF string ({exc}). Check that it is a valid URDF "
                    "document with a <robot> root element."
                ) from None
            source = _Source(urdf_string=urdf, package_dirs=tuple(package_dirs))
        else:
            path = Path(text).expanduser()
            if not path.is_file():
                raise URDFNotFoundError(
                    f"URDF file {text!r} does not exist (resolved to {str(path.resolve())!r}). "
                    "Pass an existing path, a URDF string, or use Robot.from_example(name)."
                )
            try:
                model = pin.buildModelFromUrdf(str(path))
            except (RuntimeError, ValueError) as exc:
                raise URDFParseError(
                    f"could not parse URDF file {text!r}: {exc}. Check the file is valid URDF XML."
                ) from None
            source = _Source(urdf_path=str(path.resolve()), package_dirs=tuple(package_dirs))
        return cls._finish(model, source, ee_frame, workspace, gravity, locked_joints, None, name)

    @classmethod
    def from_example(
        cls,
        robot_name: str,
        ee_frame: str | None = None,
        *,
        workspace: str | Sequence[str] | None = None,
        gravity: Sequence[float] | None = None,
        locked_joints: Mapping[str, float] | Sequence[str] = (),
    ) -> Robot:
        """Load a robot shipped by ``example-robot-data`` (e.g. ``"panda"``, ``"ur5"``).

        Only the URDF is parsed (no meshes), so this takes milliseconds. The reference
        configuration is the SRDF's reference posture when the robot has one.

        Args:
            robot_name: an example-robot-data name.
            ee_frame: end-effector frame (default: the last frame of the model).
            workspace, gravity, locked_joints: as in :meth:`from_urdf`.

        Raises:
            URDFNotFoundError: unknown robot name (the message lists close names).
            FloatingBaseError: a robot example-robot-data models with a floating base.
        """
        try:
            import example_robot_data as erd
        except ImportError as exc:  # pragma: no cover - dependency of the package
            raise RobotModelError(
                "example-robot-data is not importable; install 'example-robot-data' and "
                f"'example-robot-data-loaders' ({exc})."
            ) from None
        robots = erd.ROBOTS
        if robot_name not in robots:
            raise URDFNotFoundError(
                f"{robot_name!r} is not an example-robot-data robot; closest names: "
                f"{_closest(robot_name, sorted(robots))}."
            )
        loader = robots[robot_name]
        if getattr(loader, "free_flyer", False):
            raise FloatingBaseError(
                f"example-robot-data models {robot_name!r} with a floating base; motionforce "
                "controls fixed-base arms. Use Robot.from_urdf on its URDF to fix the base."
            )
        if not getattr(loader, "urdf_filename", ""):
            raise RobotModelError(f"{robot_name!r} has no URDF in example-robot-data.")
        rel = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
        model_path = erd.getModelPath(rel)
        urdf_path = os.path.join(model_path, rel)
        model = pin.buildModelFromUrdf(urdf_path)
        q_ref = pin.neutral(model)
        if getattr(loader, "srdf_filename", ""):
            srdf = os.path.join(model_path, loader.path, loader.srdf_subpath, loader.srdf_filename)
            pin.loadReferenceConfigurations(model, srdf, False)
            posture = getattr(loader, "ref_posture", None)
            if posture in model.referenceConfigurations:
                q_ref = model.referenceConfigurations[posture].copy()
        source = _Source(urdf_path=urdf_path, package_dirs=(os.path.join(model_path, "../.."),))
        if ee_frame is None:
            ee_frame = model.frames[model.nframes - 1].name
        return cls._finish(
            model, source, ee_frame, workspace, gravity, locked_joints, q_ref, robot_name
        )

    @classmethod
    def from_model(
        cls,
        model: pin.Model,
        ee_frame: str,
        *,
        workspace: str | Sequence[str] | None = None,
        gravity: Sequence[float] | None = None,
        locked_joints: Mapping[str, float] | Sequence[str] = (),
        q_ref: Sequence[float] | None = None,
    ) -> Robot:
        """Wrap an existing ``pinocchio.Model`` (copied, so the caller's stays untouched)."""
        if not isinstance(model, pin.Model):
            raise RobotModelError(f"model must be a pinocchio.Model, got {type(model).__name__}.")
        q0 = None if q_ref is None else as_vector(q_ref, model.nq, "q_ref")
        return cls._finish(
            pin.Model(model), _Source(), ee_frame, workspace, gravity, locked_joints, q0, None
        )

    @classmethod
    def _finish(
        cls,
        model: pin.Model,
        source: _Source,
        ee_frame: str,
        workspace: str | Sequence[str] | None,
        gravity: Sequence[float] | None,
        locked_joints: Mapping[str, float] | Sequence[str],
        q_ref: FloatArray | None,
        name: str | None,
    ) -> Robot:
        q0 = pin.neutral(model) if q_ref is None else np.array(q_ref, dtype=float)
        if locked_joints:
            model, q0, source = _lock(model, q0, source, locked_joints)
        return cls(
            model,
            ee_frame,
            workspace=workspace,
            gravity=gravity,
            q_ref=q0,
            name=name,
            _source=source,
        )

    # ------------------------------------------------------------------ properties
    @property
    def model(self) -> pin.Model:
        """The kinematic/dynamic model (do not change its structure)."""
        return self._model

    @property
    def name(self) -> str:
        return self._name

    @property
    def nq(self) -> int:
        """Size of a configuration vector."""
        return int(self._model.nq)

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (size of ``v``, ``tau``)."""
        return int(self._model.nv)

    @property
    def ee_frame(self) -> str:
        return self._ee_frame

    @property
    def ee_frame_id(self) -> int:
        return self._ee_frame_id

    @property
    def workspace(self) -> tuple[str, ...]:
        """Workspace axes, canonical order (see :mod:`motionforce.conventions`)."""
        return self._workspace

    @property
    def workspace_rows(self) -> npt.NDArray[np.intp]:
        """Indices (integers) of the workspace components among ``[x, y, z, rx, ry, rz]``."""
        return self._rows.copy()

    @property
    def workspace_dim(self) -> int:
        return len(self._workspace)

    @property
    def q_ref(self) -> FloatArray:
        """Reference configuration (neutral, or the SRDF posture for example robots)."""
        return self._q_ref.copy()

    @property
    def joint_names(self) -> list[str]:
        return [str(n) for n in list(self._model.names)[1:]]

    @property
    def gravity(self) -> FloatArray:
        return np.array(self._model.gravity.linear, dtype=float)

    def velocity_index(self, joint_name: str) -> int:
        """Index in ``v`` of a 1-DOF joint's velocity."""
        if not self._model.existJointName(joint_name):
            raise FrameNotFoundError(
                f"joint {joint_name!r} is not in {self._name!r}; closest: "
                f"{_closest(joint_name, self.joint_names)}."
            )
        return int(self._model.joints[self._model.getJointId(joint_name)].idx_v)

    # ------------------------------------------------------------------ state
    def create_state(self) -> RobotState:
        """A new state object with its own ``pinocchio.Data`` (allocate once, update often)."""
        return RobotState(self)

    def state_at(self, q: npt.ArrayLike, v: npt.ArrayLike | None = None) -> RobotState:
        """Convenience: a new state updated at ``(q, v)`` (allocates; not for control loops)."""
        return RobotState(self).update(q, np.zeros(self.nv) if v is None else v)

    def random_configuration(self, rng: np.random.Generator) -> FloatArray:
        """A configuration drawn within the joint limits (unbounded joints: within +-pi)."""
        lo = np.array(self._model.lowerPositionLimit, dtype=float)
        hi = np.array(self._model.upperPositionLimit, dtype=float)
        lo = np.where(np.isfinite(lo) & (lo > -1e10), lo, -np.pi)
        hi = np.where(np.isfinite(hi) & (hi < 1e10), hi, np.pi)
        dq = rng.uniform(-1.0, 1.0, self.nv)
        q = pin.integrate(self._model, pin.neutral(self._model), dq * np.pi)
        # 1-DOF joints with position limits: draw inside them
        for jid in range(1, self._model.njoints):
            j = self._model.joints[jid]
            if j.nq == 1:
                i = j.idx_q
                q[i] = rng.uniform(lo[i], hi[i])
        return np.asarray(q, dtype=float)

    def with_scaled_inertias(self, scale: float) -> Robot:
        """A copy of this arm whose link masses and rotational inertias are ``scale`` times
        these (a density error: each body's centre of mass is kept).

        The joints, frames, limits, workspace, end-effector frame, gravity and ``q_ref`` are
        the same, so a controller built on this robot can drive the copy as its plant (a
        mass-error study: ``Simulator(ctrl, plant=robot.with_scaled_inertias(1.2))``).
        Meshes for views are those of this robot.

        Args:
            scale: the factor, a finite number > 0 (1.2 for masses 20% heavier).

        Raises:
            RobotModelError: a scale that is not a finite positive number.
        """
        ok = isinstance(scale, int | float | np.floating | np.integer) and not isinstance(
            scale, bool
        )
        s = float(scale) if ok else math.nan
        if not (math.isfinite(s) and s > 0.0):
            raise RobotModelError(
                f"scale must be a finite number > 0 (the factor on every link mass and "
                f"rotational inertia), got {scale!r}. Pass e.g. with_scaled_inertias(1.2) for "
                "20% heavier links."
            )
        model = pin.Model(self._model)
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            # scaling the density: mass and rotational inertia together, centre of mass kept
            model.inertias[i] = pin.Inertia(inertia.mass * s, inertia.lever, inertia.inertia * s)
        return Robot(
            model,
            self._ee_frame,
            workspace=self._workspace,
            q_ref=self._q_ref,
            name=f"{self._name} x{s:g} inertia",
            _source=self._source,
        )

    # ------------------------------------------------------------------ geometry (views)
    def geometry_model(self, kind: str = "visual") -> pin.GeometryModel:
        """The visual or collision geometry, loaded on first request and cached.

        Raises:
            RobotModelError: if the robot was built from a bare model (no URDF to read).
        """
        if kind not in ("visual", "collision"):
            raise RobotModelError(f"kind must be 'visual' or 'collision', got {kind!r}.")
        if kind in self._geometry:
            return self._geometry[kind]
        gtype = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
        src = self._source
        if src.urdf_path is None and src.urdf_string is None:
            raise RobotModelError(
                f"robot {self._name!r} was built from a pinocchio.Model: there is no URDF to read "
                "meshes from. Build it with Robot.from_urdf or Robot.from_example for views."
            )
        full = (
            pin.buildModelFromUrdf(src.urdf_path)
            if src.urdf_path is not None
            else pin.buildModelFromXML(src.urdf_string)
        )
        dirs = list(src.package_dirs)
        if src.urdf_path is not None:
            geom = pin.buildGeomFromUrdf(full, src.urdf_path, gtype, package_dirs=dirs)
        else:
            geom = pin.buildGeomFromUrdfString(full, src.urdf_string, gtype, package_dirs=dirs)
        if src.locked_joint_names:
            ids = [full.getJointId(n) for n in src.locked_joint_names]
            _, geom = pin.buildReducedModel(full, geom, ids, src.locked_positions)
        self._geometry[kind] = geom
        return geom

    def __repr__(self) -> str:
        return (
            f"Robot({self._name!r}, nq={self.nq}, nv={self.nv}, ee_frame={self._ee_frame!r}, "
            f"workspace={''.join(self._workspace) if len(self._workspace) < 6 else 'pose'})"
        )


def _lock(
    model: pin.Model,
    q0: FloatArray,
    source: _Source,
    locked_joints: Mapping[str, float] | Sequence[str],
) -> tuple[pin.Model, FloatArray, _Source]:
    """Build the reduced model with the given joints fixed."""
    if isinstance(locked_joints, str):
        locked_joints = [locked_joints]
    positions = dict(locked_joints) if isinstance(locked_joints, Mapping) else {}
    names = list(locked_joints)
    names_all = [str(n) for n in list(model.names)[1:]]
    q_lock = np.array(q0, dtype=float)
    ids = []
    for name in names:
        if not model.existJointName(name):
            raise FrameNotFoundError(
                f"locked joint {name!r} is not a joint of the model; closest joint names: "
                f"{_closest(name, names_all)}."
            )
        jid = model.getJointId(name)
        joint = model.joints[jid]
        if name in positions:
            if joint.nq != 1:
                raise RobotModelError(
                    f"locked joint {name!r} has nq={joint.nq}; give its position by listing the "
                    "name only (it is locked at the reference configuration)."
                )
            q_lock[joint.idx_q] = float(positions[name])
        ids.append(jid)
    reduced = pin.buildReducedModel(model, ids, q_lock)
    parts = []
    for kept in list(reduced.names)[1:]:
        joint = model.joints[model.getJointId(kept)]
        parts.append(q_lock[joint.idx_q : joint.idx_q + joint.nq])
    q_red = np.concatenate(parts) if parts else np.zeros(0)
    new_source = _Source(
        urdf_path=source.urdf_path,
        urdf_string=source.urdf_string,
        package_dirs=source.package_dirs,
        locked_joint_names=tuple(names),
        locked_positions=q_lock,
    )
    return reduced, q_red, new_source


class RobotState:
    """Every Pinocchio term of one robot at one ``(q, v)``, computed once by :meth:`update`.

    Attributes after ``update(q, v)`` (read-only arrays; each update makes new ones, so an
    array read before an update keeps that state's values; frames per
    :mod:`motionforce.conventions`):

    * ``D`` (nv x nv): joint-space mass matrix (eqn 2.1), full symmetric, kg m^2.
    * ``H`` (nv): Coriolis, centrifugal and gravity torques, ``nonLinearEffects``.
    * ``placement``: end-effector pose ``chi`` in the world (``pinocchio.SE3``).
    * ``J6`` (6 x nv): frame Jacobian in ``LOCAL_WORLD_ALIGNED``; ``J_E`` its workspace rows.
    * ``drift6`` (6): classical drift ``Jdot_E qd``, so ``nudot = J_E qdd + Jdot_E qd`` is
      the classical acceleration; ``drift`` its workspace rows.
    * ``twist6`` (6): ``nu = J6 v``; ``twist`` its workspace rows (eqn 2.5).

    The ``pinocchio.Data`` is exposed as :attr:`data` for terms motionforce does not wrap
    (joint placements, frame placements: all up to date after ``update``).
    """

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        model = robot.model
        self._model = model
        self._data = model.createData()
        nv, nq = model.nv, model.nq
        rows = robot.workspace_rows
        self._rows = rows
        k = len(rows)
        # workspace rows: a slice (a view, no copy per step) when they are contiguous
        contiguous = bool(np.all(np.diff(rows) == 1)) if k > 1 else True
        self._row_slice = slice(int(rows[0]), int(rows[-1]) + 1) if contiguous else None
        self._q = self._v = self._H = self._drift6 = self._twist6 = np.zeros(0)
        self._D = self._J6 = self._J_E = np.zeros((0, 0))
        self._drift = self._twist = np.zeros(0)
        self._nv1 = nv == 1
        self._placement = pin.SE3.Identity()
        self._oMf = self._data.oMf[robot.ee_frame_id]  # a live reference into data
        self._shape_q, self._shape_v = (nq,), (nv,)
        self._zero_a = np.zeros(nv)
        self._fid = robot.ee_frame_id
        self._updated = False
        self._factored = False  # D's Cholesky factors in data (mass_solve)
        self._hint_q = f"The robot {robot.name!r} has nq={nq}."
        self._hint_v = f"The robot {robot.name!r} has nv={nv}."

    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def data(self) -> pin.Data:
        return self._data

    def update(self, q: npt.ArrayLike, v: npt.ArrayLike) -> RobotState:
        """Compute all terms at configuration ``q`` (nq) and velocity ``v`` (nv).

        One call runs ``crba``, ``nonLinearEffects``, forward kinematics with zero
        acceleration, the joint Jacobians and the end-effector frame terms; each term is
        computed once here and the getters only read.

        Raises:
            ShapeError: ``q`` or ``v`` of the wrong length.
            NonFiniteError: NaN or inf in ``q`` or ``v``.
        """
        model, data, fid = self._model, self._data, self._fid
        if (  # the control loop's case, checked in one pass: float vectors, all finite
            type(q) is np.ndarray
            and type(v) is np.ndarray
            and q.dtype is _F64
            and v.dtype is _F64
            and q.shape == self._shape_q
            and v.shape == self._shape_v
            and both_finite(q, v)
        ):
            qa, va = q.copy(), v.copy()
        else:  # anything else (or a sum that overflows): the full checks and their messages
            qa = as_vector(q, model.nq, "q", hint=self._hint_q).copy()
            va = as_vector(v, model.nv, "v", hint=self._hint_v).copy()
        # Pinocchio's bindings return fresh arrays (crba's D full and symmetric): they are
        # kept as they are, read-only, so a term read after the next update is still this
        # state's (no copy into shared buffers)
        D: FloatArray = pin.crba(model, data, qa)
        H: FloatArray = pin.nonLinearEffects(model, data, qa, va)
        pin.forwardKinematics(model, data, qa, va, self._zero_a)
        pin.computeJointJacobians(model, data)
        pin.updateFramePlacement(model, data, fid)
        J6: FloatArray = pin.getFrameJacobian(model, data, fid, _LWA)
        if self._nv1:  # for nv = 1 the binding returns the 6 x 1 Jacobian as a (6,) vector
            J6 = J6.reshape(6, 1)
        drift6: FloatArray = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector
        twist6: FloatArray = J6.dot(va)
        for arr in (qa, va, D, H, J6, drift6, twist6):
            arr.setflags(write=False)
        sl = self._row_slice
        if sl is None:
            rows = self._rows
            J_E, drift, twist = J6[rows], drift6[rows], twist6[rows]
            for arr in (J_E, drift, twist):
                arr.setflags(write=False)
        elif sl.stop - sl.start == 6:
            J_E, drift, twist = J6, drift6, twist6
        else:
            J_E, drift, twist = J6[sl], drift6[sl], twist6[sl]
        self._q, self._v, self._D, self._H, self._J6 = qa, va, D, H, J6
        self._drift6, self._twist6, self._J_E, self._drift, self._twist = (
            drift6,
            twist6,
            J_E,
            drift,
            twist,
        )
        self._placement = self._oMf  # a reference into data, refreshed by each update
        self._updated = True
        self._factored = False
        return self

    def mass_solve(self, x: FloatArray) -> FloatArray:
        """``D^-1 x`` for a float vector ``x`` (nv,), a new array: Pinocchio's sparse
        Cholesky factorisation of ``D`` (``pinocchio.cholesky``), computed once per update
        on the first call (in :attr:`data`, from the mass matrix of the update)."""
        self._check()
        if not self._factored:
            pin.cholesky.decompose(self._model, self._data)
            self._factored = True
        out: FloatArray = pin.cholesky.solve(self._model, self._data, x)
        return out

    def _check(self) -> None:
        if not self._updated:
            raise ShapeError("RobotState has not been updated yet: call state.update(q, v) first.")

    @property
    def q(self) -> FloatArray:
        self._check()
        return self._q

    @property
    def v(self) -> FloatArray:
        self._check()
        return self._v

    @property
    def D(self) -> FloatArray:
        """Mass matrix ``D(q)``, (nv, nv)."""
        self._check()
        return self._D

    @property
    def H(self) -> FloatArray:
        """``H(q, qd)``: Coriolis + centrifugal + gravity, (nv,)."""
        self._check()
        return self._H

    @property
    def placement(self) -> pin.SE3:
        """End-effector placement ``chi`` in the world.

        A view into the state's ``pinocchio.Data``, overwritten by the next update (like
        the arrays): keep a copy with ``pinocchio.SE3(state.placement)``.
        """
        self._check()
        return self._placement

    @property
    def position(self) -> FloatArray:
        """End-effector origin in the world, m, (3,)."""
        self._check()
        return np.array(self._placement.translation)

    @property
    def rotation(self) -> FloatArray:
        """End-effector orientation (world from local), (3, 3)."""
        self._check()
        return np.array(self._placement.rotation)

    @property
    def J6(self) -> FloatArray:
        """Frame Jacobian, ``LOCAL_WORLD_ALIGNED``, (6, nv)."""
        self._check()
        return self._J6

    @property
    def J_E(self) -> FloatArray:
        """Workspace rows of the frame Jacobian, (k, nv) (eqn 2.5)."""
        self._check()
        return self._J_E

    @property
    def drift6(self) -> FloatArray:
        """Classical drift ``Jdot_E qd``, (6,)."""
        self._check()
        return self._drift6

    @property
    def drift(self) -> FloatArray:
        """Workspace rows of the classical drift, (k,)."""
        self._check()
        return self._drift

    @property
    def twist6(self) -> FloatArray:
        """End-effector twist ``nu = J6 v``, (6,)."""
        self._check()
        return self._twist6

    @property
    def twist(self) -> FloatArray:
        """Workspace rows of the twist, (k,)."""
        self._check()
        return self._twist

    def workspace_dynamics(self) -> WorkspaceDynamics:
        """``M`` and ``V`` of eqns 2.3-2.4, computed on this call from the stored terms.

        Needs a square, invertible ``J_E`` (``nv`` equal to the workspace dimension).

        Raises:
            RobotModelError: ``J_E`` is not square.
            SingularPartitionError: ``J_E`` is singular at this configuration.
        """
        from .errors import SingularPartitionError

        J = self.J_E
        if J.shape[0] != J.shape[1]:
            raise RobotModelError(
                f"workspace dynamics need a square J_E; this robot has a {J.shape[0]} x "
                f"{J.shape[1]} J_E (workspace {self._robot.workspace}, nv={self._model.nv})."
            )
        cond = np.linalg.cond(J)
        if not np.isfinite(cond) or cond > 1e12:
            raise SingularPartitionError(
                f"J_E is singular at q={self.q.tolist()} (condition number {cond:.3g}); the "
                "workspace dynamics are undefined there. Move away from the singularity."
            )
        Jinv = np.linalg.inv(J)
        M = Jinv.T @ self.D @ Jinv
        V = Jinv.T @ (self.H - self.D @ (Jinv @ self.drift))
        return WorkspaceDynamics(M=M, V=V)

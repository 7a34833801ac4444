"""The constraint manifold: implicit-function partition and motion/force subspaces.

Section 3 of the paper, done numerically for any arm and any constraint, fixed or moving
(eqns 3.1-3.9 and 3.1'-3.7''). With ``h(q, t) = h(f(q), t)`` (m equations) and
``A = dh/dq = G J_E`` (m x nv):

* the joints split into ``q1`` (l = nv - m independent ones) and ``q2`` (m dependent ones),
  chosen by column-pivoted QR on ``A`` so that ``A2 = dh/dq2`` is well conditioned;
* ``q2 = g(q1, t)`` is solved by Newton's method on ``h = 0`` (eqn 3.3, 3.4');
* ``grad g = -A2^-1 A1``, ``J_g = [I; grad g]`` (eqn 3.5), ``gbar = [0; -A2^-1 h_t]``
  (eqn 3.7''), so ``qd = J_g qd1 + gbar`` (eqn 3.5');
* the acceleration drift ``Jdot_g qd1 + d gbar/dt = [0; -A2^-1 gamma]`` with
  ``hddot = A qdd + gamma``, so ``qdd = J_g qdd1 + drift`` on the manifold;
* ``J = J_E J_g`` (eqn 3.6) and the projectors ``Pi_m``, ``Pi_f`` (eqns 3.8, 3.9) acting on
  workspace twists and wrenches.

Joint indices are indices into the velocity vector ``v`` (they coincide with ``q`` for
revolute and prismatic joints; configurations are moved with ``pinocchio.integrate``).
See :mod:`motionforce.conventions` for frames and signs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ._small import inv_small
from ._validation import (
    ROBOT_HINT,
    FloatArray,
    all_finite,
    as_int,
    as_positive,
    as_real,
    as_vector,
    check_finite,
    require_instance,
)
from .constraints.base import Constraint, ConstraintTerms
from .errors import (
    ConstraintError,
    ConstraintOutputError,
    ConvergenceError,
    NonFiniteError,
    PartitionError,
    SingularPartitionError,
)
from .partition import (
    ManifoldRow,
    ManifoldState,
    Partition,
    StateLayout,
    choose_partition,
    projectors_from_motion_jacobian,
)
from .robot import Robot, RobotState

_T_HINT = "Pass the time in s as a float, e.g. 0.0."

__all__ = [
    "ConstraintManifold",
    "ManifoldRow",
    "ManifoldState",
    "Partition",
    "StateLayout",
    "choose_partition",
    "projectors_from_motion_jacobian",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _shape_safe() -> tuple[type, ...]:
    from .constraints import (
        AxisAlignment,
        Circle,
        Cylinder,
        FixedOrientation,
        FlatFaceOnPlane,
        Plane,
        Sphere,
    )

    return (AxisAlignment, Circle, Cylinder, FixedOrientation, FlatFaceOnPlane, Plane, Sphere)


_SHAPE_SAFE = _shape_safe()
_ROW_TERMS = tuple(c for c in _SHAPE_SAFE if c.__name__ in ("Cylinder", "Plane", "Sphere"))


class ConstraintManifold:
    """The manifold ``h(f(q), t) = 0`` of a robot and a constraint (Section 3).

    Args:
        robot: the arm.
        constraint: the contact constraint, ``m = constraint.dim < robot.nv``.
        partition: the dependent joints ``q2`` (names or velocity indices, ``m`` of them);
            default: chosen by column-pivoted QR at the first evaluation.
        auto_repartition: re-choose the partition when the conditioning
            ``|A|_F |A2^-1|_F`` exceeds ``repartition_threshold``. The joint velocity
            ``J_g qd1 + gbar`` and acceleration ``J_g qdd1 + accel_drift`` of a given motion
            and the projectors do not depend on the partition, so they stay continuous;
            ``accel_drift`` alone is the particular solution with zero ``q1`` entries and
            jumps (by a vector of the null space of ``A``).
        repartition_threshold: conditioning that triggers a re-partition (default 1e3).
        singular_threshold: the partition is reported singular when
            ``|G|_F |J_E|_F |A2^-1|_F`` exceeds it (default 1e10): ``A2`` is small compared
            with the size ``A`` has away from singularities (so an arm stretched to full
            reach on a surface is caught, though its ``A`` is round-off).
        newton_tol: Newton stops when ``max |h| <= newton_tol`` (units of ``h``).
        newton_max_iter: Newton iteration limit.
        max_newton_step: largest joint step of one Newton iteration (rad or m).

    Raises:
        ConstraintError: ``m >= nv`` (no motion left), or a bad option.
    """

    def __init__(
        self,
        robot: Robot,
        constraint: Constraint,
        *,
        partition: Sequence[str | int] | None = None,
        auto_repartition: bool = True,
        repartition_threshold: float = 1e3,
        singular_threshold: float = 1e10,
        newton_tol: float = 1e-13,
        newton_max_iter: int = 50,
        max_newton_step: float = 0.5,
    ) -> None:
        if not isinstance(constraint, Constraint):
            raise ConstraintError(
                f"constraint must be a motionforce.constraints.Constraint, got "
                f"{type(constraint).__name__}; wrap a function with FunctionConstraint."
            )
        require_instance(robot, Robot, "robot", error=ConstraintError, hint=ROBOT_HINT)
        m, nv = int(constraint.dim), robot.nv
        if m >= nv:
            raise ConstraintError(
                f"the constraint has m = {m} equations but the robot has only nv = {nv} joints: "
                f"no motion is left (need m < nv). Use fewer constraint rows or a robot with "
                "more joints."
            )
        rep_thr = as_real(repartition_threshold, "repartition_threshold", error=ConstraintError)
        sing_thr = as_real(singular_threshold, "singular_threshold", error=ConstraintError)
        if not 1.0 < rep_thr < sing_thr:
            raise ConstraintError(
                "thresholds must satisfy 1 < repartition_threshold < singular_threshold, got "
                f"{repartition_threshold!r} and {singular_threshold!r}; keep the defaults "
                "(1e3, 1e10) unless you have measured the conditioning of your set-up."
            )
        newton_tol = as_positive(newton_tol, "newton_tol", error=ConstraintError)
        max_newton_step = as_positive(max_newton_step, "max_newton_step", error=ConstraintError)
        newton_max_iter = as_int(
            newton_max_iter, "newton_max_iter", minimum=1, error=ConstraintError
        )
        self._robot = robot
        self._constraint = constraint
        self._m = m
        self._nv = nv
        self._hint_q = f"Pass a configuration of the robot {robot.name!r} (nq = {robot.nq})."
        self._hint_v = f"Pass a velocity of the robot {robot.name!r} (nv = {nv})."
        self._auto = bool(auto_repartition)
        self._rep_thr = rep_thr
        self._sing_thr = sing_thr
        self._tol = float(newton_tol)
        self._max_iter = int(newton_max_iter)
        self._max_step = float(max_newton_step)
        rows = robot.workspace_rows
        self._rows = rows
        self._off_rows = np.array([i for i in range(6) if i not in rows], dtype=int)
        self._partition: Partition | None = (
            None if partition is None else self._partition_from_user(partition)
        )
        self._user_partition = partition is not None
        self._model = robot.model
        self._data = robot.model.createData()  # for Newton; never the controller's Data
        self._workspace_checked = False
        self._layouts: dict[Partition, StateLayout] = {}
        self._last_layout: StateLayout | None = None
        self._last_part: Partition | None = None
        self._stationary = bool(constraint.is_stationary)
        # workspace columns of G: None (all six), a slice (contiguous) or an index array
        if len(rows) == 6:
            self._G_cols: Any = None
        elif len(rows) == 1 or bool(np.all(np.diff(rows) == 1)):
            self._G_cols = slice(int(rows[0]), int(rows[-1]) + 1)
        else:
            self._G_cols = rows
        self._last_scale = 1.0  # |G| |J_E| at the last Newton evaluation
        # the built-in surfaces return terms of the right shapes by construction (a
        # structural fact): only other constraints get the shape test at each step
        self._trusted_shapes = type(constraint) in _SHAPE_SAFE
        # evaluate_row: the built-in one-equation surfaces give their terms as floats
        self._row_terms = constraint.row_terms if type(constraint) in _ROW_TERMS else None  # type: ignore[attr-defined]

    # ------------------------------------------------------------------ properties
    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def constraint(self) -> Constraint:
        return self._constraint

    @property
    def m(self) -> int:
        """Number of constraint equations."""
        return self._m

    @property
    def l(self) -> int:  # noqa: E743 - the paper's name
        """Number of independent coordinates ``l = nv - m``."""
        return self._nv - self._m

    @property
    def repartition_threshold(self) -> float:
        """Conditioning ``|A|_F |A2^-1|_F`` above which the partition is re-chosen."""
        return self._rep_thr

    @property
    def singular_threshold(self) -> float:
        """``|G|_F |J_E|_F |A2^-1|_F`` above which the partition is reported singular."""
        return self._sing_thr

    @property
    def auto_repartition(self) -> bool:
        """True when :meth:`evaluate` may re-choose the partition."""
        return self._auto

    def partition_indices(
        self, part: Partition
    ) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
        """``(independent, dependent)`` velocity indices of ``part`` as read-only int arrays
        (cached: the same arrays for the same partition, for fancy indexing in the loop)."""
        return self._index_arrays(part)

    @property
    def partition(self) -> Partition | None:
        """The current partition (None before the first evaluation without a user choice)."""
        return self._partition

    def set_partition(self, partition: Sequence[str | int] | Partition) -> None:
        """Fix the dependent joints (names or velocity indices).

        Raises:
            PartitionError: not ``m`` distinct joints of this robot.
        """
        if isinstance(partition, Partition):
            if partition.m != self._m or sorted(
                partition.independent + partition.dependent
            ) != list(range(self._nv)):
                raise PartitionError(
                    f"partition {partition} does not split the nv = {self._nv} velocity indices "
                    f"into l = {self.l} independent and m = {self._m} dependent ones; build it "
                    "from this manifold (ManifoldState.partition) or pass joint names."
                )
            self._partition = partition
        else:
            self._partition = self._partition_from_user(partition)

    def _partition_from_user(self, dependent: Sequence[str | int]) -> Partition:
        idx: list[int] = []
        if isinstance(dependent, (str, bytes)) or not isinstance(dependent, Sequence):
            raise PartitionError(
                f"partition must be a list of m = {self._m} joint names or velocity indices, "
                f"got {dependent!r}; e.g. partition=[{self._robot.joint_names[-1]!r}]."
            )
        for d in dependent:
            if isinstance(d, str):
                idx.append(self._robot.velocity_index(d))
            elif (
                isinstance(d, (int, np.integer))
                and not isinstance(d, bool)
                and 0 <= int(d) < self._nv
            ):
                idx.append(int(d))
            else:
                raise PartitionError(
                    f"partition entry {d!r} is neither a joint name nor a velocity index in "
                    f"[0, {self._nv}); joint names: {list(self._robot.joint_names)}."
                )
        if len(set(idx)) != self._m:
            raise PartitionError(
                f"partition must name exactly m = {self._m} distinct dependent joints, got "
                f"{list(dependent)}; give one joint per constraint equation."
            )
        dep = tuple(sorted(idx))
        return Partition(tuple(i for i in range(self._nv) if i not in dep), dep)

    # ------------------------------------------------------------------ helpers
    def _terms(self, placement: pin.SE3, t: float, twist6: FloatArray) -> Any:
        terms = self._constraint.evaluate(placement, t, twist6)
        # cheap shape and finiteness tests per step; the full diagnosis only when one fails
        m = self._m
        try:
            ok = (
                terms.G.shape == (m, 6)
                and terms.h.shape == (m,)
                and terms.h_t.shape == (m,)
                and terms.drift.shape == (m,)
                and all_finite(terms.h)
                and all_finite(terms.G)
                and all_finite(terms.h_t)
                and all_finite(terms.drift)
            )
        except AttributeError:
            ok = False
        if not ok:
            self._diagnose(terms, placement, t, twist6)
        return terms

    def _diagnose(
        self, terms: Any, placement: pin.SE3, t: float, twist6: FloatArray | None = None
    ) -> None:
        m = self._m
        cname = type(self._constraint).__name__
        for name, shape in (("h", (m,)), ("G", (m, 6)), ("h_t", (m,)), ("drift", (m,))):
            arr = np.asarray(getattr(terms, name, None))
            if arr.shape != shape or arr.dtype.kind not in "iuf":
                raise ConstraintOutputError(
                    f"{cname}.{name} has shape {np.shape(arr)}, expected {shape} (real values; "
                    f"got dtype {arr.dtype}); fix the constraint's evaluate() "
                    "(motionforce.constraints.check_derivatives tests a constraint)."
                )
        for name in ("h", "G", "h_t", "drift"):
            arr = np.asarray(getattr(terms, name))
            if not np.all(np.isfinite(arr)):
                speed = (
                    ""
                    if twist6 is None
                    else f" and end-effector twist {np.asarray(twist6).tolist()}"
                )
                cause = (
                    "The drift is quadratic in the twist: a twist this large overflows double "
                    "precision; check that v is a joint velocity in rad/s (m/s) from a real sensor."
                    if name == "drift" and twist6 is not None and not np.all(np.abs(twist6) < 1e100)
                    else f"Check {cname} at this pose (a division by zero, a point at the "
                    "surface's centre or axis), or keep the arm away from it."
                )
                raise ConstraintOutputError(
                    f"{cname} returned a non-finite {name} = {arr.tolist()} at t = {t}, "
                    f"position {np.asarray(placement.translation).tolist()}{speed}. {cause}"
                )

    def _check_workspace(self, G: FloatArray) -> None:
        if self._off_rows.size and np.any(
            np.abs(G[:, self._off_rows]) > 1e-12 * (1 + np.abs(G).max())
        ):
            from .conventions import AXES

            used = [AXES[i] for i in self._off_rows if np.any(np.abs(G[:, i]) > 1e-12)]
            raise ConstraintError(
                f"the constraint depends on pose coordinates {used} outside the robot's "
                f"workspace {list(self._robot.workspace)}; enlarge the workspace or use a "
                "constraint of the workspace coordinates only."
            )

    def layout(self, part: Partition) -> StateLayout:
        """The :class:`~motionforce.partition.StateLayout` of ``part`` (index arrays and the
        ``J_g`` template; cached: the same object for the same partition)."""
        if part is self._last_part:
            return self._last_layout  # type: ignore[return-value]
        lay = self._layouts.get(part)
        if lay is None:
            lay = self._layouts[part] = StateLayout(part, self._nv, self._stationary)
        self._last_part, self._last_layout = part, lay
        return lay

    def _index_arrays(self, part: Partition) -> tuple[Any, Any]:
        lay = self.layout(part)
        return lay.ind, lay.dep

    def _invert_A2(self, A: FloatArray, part: Partition) -> tuple[FloatArray | None, float, float]:
        """``(A2^-1, cond, |A2^-1|_F)``; for ``m = 1`` the inverse is left to the
        :class:`ManifoldState` (``1 / a``, built if it is read) and only its norm is formed."""
        if self._m == 1:
            a = abs(float(A[0, part.dependent[0]]))
            if a == 0.0:
                return None, np.inf, np.inf
            return None, math.sqrt(float(np.vdot(A, A))) / a, 1.0 / a
        inv = inv_small(A[:, self._index_arrays(part)[1]])
        if inv is None:
            return None, np.inf, np.inf
        inv_norm = math.sqrt(float(np.vdot(inv, inv)))
        return inv, math.sqrt(float(np.vdot(A, A))) * inv_norm, inv_norm

    # ------------------------------------------------------------------ hot path
    def evaluate(self, state: RobotState, t: float, *, commit: bool = True) -> ManifoldState:
        """All manifold terms at the state's ``(q, v)`` and time ``t`` (one call per step).

        The state must be up to date (``state.update(q, v)`` called). May re-partition (see
        the class docstring); the returned :class:`ManifoldState` says so. The new partition
        is kept only when the evaluation succeeds (a raised error leaves the manifold as it
        was), and with ``commit=False`` not even then: the caller keeps it with
        ``set_partition(ms.partition)`` once its own step has succeeded (what
        :class:`~motionforce.MotionForceController` does).

        Raises:
            SingularPartitionError: no partition gives an invertible ``A2``.
            ConstraintOutputError: the constraint returned a wrong shape or NaN.
            ConstraintError: the constraint depends on coordinates outside the workspace.
        """
        placement = state.placement
        twist6 = state.twist6
        terms = self._constraint.evaluate(placement, t, twist6)
        m = self._m
        try:
            G, h, h_t, c = terms.G, terms.h, terms.h_t, terms.drift
            shapes_ok = self._trusted_shapes or (
                G.shape == (m, 6) and h.shape == (m,) and h_t.shape == (m,) and c.shape == (m,)
            )
        except AttributeError:
            shapes_ok = False
        if not shapes_ok:
            self._diagnose(terms, placement, t, twist6)
        J6 = state.J6
        # gamma = G nudot_drift + c is non-finite whenever G or c is: one test covers the
        # constraint's terms and the drift; the full diagnosis runs only when it fails
        gamma = G.dot(state.drift6) + c
        if m == 1:
            finite = math.isfinite(float(h[0]) + float(h_t[0]) + float(gamma[0]))
        else:
            finite = math.isfinite(sum(h.tolist()) + sum(h_t.tolist()) + sum(gamma.tolist()))
        if not finite or not self._workspace_checked:
            self._check_terms(terms, placement, t, twist6, G, gamma, state)
        A = G.dot(J6)
        scale = math.sqrt(float(np.vdot(G, G)) * float(np.vdot(J6, J6)))
        repartitioned = False
        part = self._partition
        if part is None:
            part = self._choose(A, scale, state, t)
        A2inv, cond, inv_norm = self._invert_A2(A, part)
        if cond > self._rep_thr and self._auto:
            best = self._choose(A, scale, state, t)
            if best != part:
                inv_b, cond_b, norm_b = self._invert_A2(A, best)
                if cond_b < 0.5 * cond:
                    part, A2inv, cond, inv_norm = best, inv_b, cond_b, norm_b
                    repartitioned = True
        singular = np.inf if cond == np.inf else scale * inv_norm
        if not singular <= self._sing_thr:
            self._raise_singular(singular, part, state, t)
        G_w = G if self._G_cols is None else G[:, self._G_cols]
        if commit:
            self._partition = part
        # grad_g, J_g, gbar, accel_drift and Pi_f are built on first read (ManifoldState)
        return ManifoldState(
            t, h, G, G_w, h_t, A, gamma, part, None, None, None, None, state.J_E, None, cond,
            repartitioned, A2inv, self.layout(part),
        )  # fmt: skip

    def evaluate_row(self, state: RobotState, t: float) -> ManifoldRow:
        """:meth:`evaluate` for a one-equation constraint (``m = 1``), in Python floats: the
        same terms, checks and partition rule, and the partition is not kept (the caller
        keeps it, like ``evaluate(..., commit=False)``). The built-in
        :class:`~motionforce.constraints.Plane`, :class:`~motionforce.constraints.Sphere`
        and :class:`~motionforce.constraints.Cylinder` give their terms as floats
        (``row_terms``); other constraints' ``evaluate`` arrays are read as floats.

        Raises:
            ConstraintError: ``m != 1``; and the errors of :meth:`evaluate`.
        """
        if self._m != 1:
            raise ConstraintError(
                f"evaluate_row is for one-equation constraints; this one has m = {self._m}. "
                "Use evaluate()."
            )
        placement = state.placement
        twist6 = state.twist6
        terms: Any = None
        if self._row_terms is not None:
            h, G, h_t, c = self._row_terms(placement, t, twist6.tolist())
        else:
            terms = self._constraint.evaluate(placement, t, twist6)
            try:
                shapes_ok = self._trusted_shapes or (
                    terms.G.shape == (1, 6) and terms.h.shape == (1,)
                    and terms.h_t.shape == (1,) and terms.drift.shape == (1,)
                )  # fmt: skip
            except AttributeError:
                shapes_ok = False
            if not shapes_ok:
                self._diagnose(terms, placement, t, twist6)
            G = tuple(terms.G[0].tolist())
            h, h_t, c = float(terms.h[0]), float(terms.h_t[0]), float(terms.drift[0])
        d0, d1, d2, d3, d4, d5 = state.drift6.tolist()
        g0, g1, g2, g3, g4, g5 = G
        gamma = g0 * d0 + g1 * d1 + g2 * d2 + g3 * d3 + g4 * d4 + g5 * d5 + c
        if not math.isfinite(h + h_t + gamma) or not self._workspace_checked:
            if terms is None:
                terms = ConstraintTerms(
                    np.array([h]), np.array([G]), np.array([h_t]), np.array([c])
                )
            self._check_terms(
                terms, placement, t, twist6, terms.G, np.array([gamma]), state
            )  # fmt: skip
        J6 = state.J6
        G_arr = np.array(G)
        A = G_arr.dot(J6)
        gg = g0 * g0 + g1 * g1 + g2 * g2 + g3 * g3 + g4 * g4 + g5 * g5
        scale = math.sqrt(gg * float(np.vdot(J6, J6)))
        norm_a = math.sqrt(float(A.dot(A)))
        repartitioned = False
        part = self._partition
        if part is None:
            part = self._choose(A[None, :], scale, state, t)
        ad = abs(float(A[part.dependent[0]]))
        cond = norm_a / ad if ad else math.inf
        if cond > self._rep_thr and self._auto:
            best = self._choose(A[None, :], scale, state, t)
            if best != part:
                ad_b = abs(float(A[best.dependent[0]]))
                cond_b = norm_a / ad_b if ad_b else math.inf
                if cond_b < 0.5 * cond:
                    part, ad, cond = best, ad_b, cond_b
                    repartitioned = True
        singular = math.inf if cond == math.inf else scale / ad
        if not singular <= self._sing_thr:
            self._raise_singular(singular, part, state, t)
        cols = self._G_cols
        return ManifoldRow(
            t, h, G_arr, G_arr if cols is None else G_arr[cols], h_t, A, gamma, gg, part,
            cond, repartitioned, self.layout(part), state.J_E,
        )  # fmt: skip

    def _raise_singular(
        self, singular: float, part: Partition, state: RobotState, t: float
    ) -> NoReturn:
        raise SingularPartitionError(
            f"A2 = dh/dq2 is singular at t = {t}, q = {np.round(state.q, 6).tolist()} "
            f"(|G| |J_E| |A2^-1| = {singular:.3g} > singular_threshold "
            f"{self._sing_thr:.3g}, dependent joints "
            f"{[self._robot.joint_names[i] for i in part.dependent]}). The arm is at a "
            "configuration where it cannot move along a constraint direction; choose a "
            "start or path away from it (or, if the partition was fixed by hand, let the "
            "manifold choose it: auto_repartition=True, no partition=)."
        )

    def frozen_gamma(self, state: RobotState, ms: ManifoldState, t: float) -> FloatArray:
        """``gamma`` (m,) with the surface's time terms removed (the controller's
        ``surface_motion_terms=False``, an ablation of eqn 16').

        The constraint drift ``c(nu, t)`` is a quadratic form in ``(nu, 1)``; its pure
        curvature part is ``(c(nu) + c(-nu)) / 2 - c(0)``, which is what a controller
        designed for a stationary surface uses.
        """
        c = self._constraint
        pl, nu = state.placement, state.twist6
        curv = 0.5 * (c.drift(pl, t, nu) + c.drift(pl, t, -nu)) - c.drift(pl, t, np.zeros(6))
        gamma: FloatArray = ms.G @ state.drift6 + curv
        return gamma

    def frozen_drift(self, state: RobotState, ms: ManifoldState, t: float) -> FloatArray:
        """The acceleration drift (nv,) of :meth:`frozen_gamma`: ``[0; -A2^-1 gamma]``."""
        gamma = self.frozen_gamma(state, ms, t)
        dep = self.partition_indices(ms.partition)[1]
        out = np.zeros(self._nv)
        out[dep] = -np.linalg.solve(ms.A[:, dep], gamma)
        return out

    def _check_terms(
        self,
        terms: Any,
        placement: pin.SE3,
        t: float,
        twist6: FloatArray,
        G: FloatArray,
        gamma: FloatArray,
        state: RobotState,
    ) -> None:
        """The checks of :meth:`evaluate` in full, in their order: finite terms (the
        diagnosis names the bad one), the workspace columns of ``G`` (structural, once),
        then a finite drift ``gamma``."""
        if not (
            all_finite(terms.h)
            and all_finite(G)
            and all_finite(terms.h_t)
            and all_finite(terms.drift)
        ):
            self._diagnose(terms, placement, t, twist6)
        if not self._workspace_checked:
            if self._off_rows.size:
                self._check_workspace(G)  # structural (G's columns): checked on first use
            self._workspace_checked = True
        if not all_finite(gamma):
            raise NonFiniteError(
                f"the constraint's acceleration drift gamma = {gamma.tolist()} is not finite at "
                f"t = {t}, q = {np.round(state.q, 6).tolist()}: the end-effector's velocity "
                f"terms overflow with v = {state.v.tolist()} (max |v| = "
                f"{float(np.max(np.abs(state.v))):.3g}). No physical joint velocity is this "
                "large: check the velocity measurement and its units (rad/s, m/s)."
            )

    def _choose(self, A: FloatArray, scale: float, state: RobotState, t: float) -> Partition:
        """:func:`choose_partition`, its error completed with the configuration."""
        try:
            return choose_partition(A, scale)
        except SingularPartitionError as exc:
            raise SingularPartitionError(
                f"at t = {t}, q = {np.round(state.q, 6).tolist()}: {exc}"
            ) from None

    # ------------------------------------------------------------------ Newton
    def _h_and_A(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        model, data, fid = self._model, self._data, self._robot.ee_frame_id
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        placement = data.oMf[fid]
        h = np.asarray(self._constraint.value(placement, t), dtype=float)
        if h.shape != (self._m,) or not np.all(np.isfinite(h)):
            raise ConstraintOutputError(
                f"{type(self._constraint).__name__}.value returned {h.tolist()} (shape "
                f"{h.shape}) at t = {t}; expected {self._m} finite values."
            )
        G = np.asarray(self._constraint.jacobian(placement, t), dtype=float)
        if G.shape != (self._m, 6) or not np.all(np.isfinite(G)):
            raise ConstraintOutputError(
                f"{type(self._constraint).__name__}.jacobian returned shape {G.shape} (values "
                f"{G.tolist()}) at t = {t}; expected a finite ({self._m}, 6) matrix."
            )
        J6 = np.reshape(pin.computeFrameJacobian(model, data, q, fid, _LWA), (6, model.nv))
        self._last_scale = math.sqrt(float(np.vdot(G, G)) * float(np.vdot(J6, J6)))
        return h, G @ J6

    def solve(
        self, q: npt.ArrayLike, t: float = 0.0, *, partition: Partition | None = None
    ) -> FloatArray:
        """``q`` with its ``q2`` part replaced by ``g(q1, t)`` (eqns 3.3, 3.4'), by Newton.

        ``q`` is both the source of ``q1`` (kept) and the warm start of ``q2``.

        Raises:
            ConvergenceError: no convergence within the iteration limit (e.g. the surface
                is out of reach with these ``q1``).
            SingularPartitionError: ``A2`` singular during the iteration.
        """
        q_, t_ = as_vector(q, self._robot.nq, "q", hint=self._hint_q), as_real(t, "t", hint=_T_HINT)
        return self._solve(q_, t_, partition)

    def _solve(self, q: FloatArray, t: float, partition: Partition | None) -> FloatArray:
        """:meth:`solve` on checked inputs."""
        h, A = self._h_and_A(q, t)
        if partition is not None and not isinstance(partition, Partition):
            raise PartitionError(
                f"partition must be a Partition (e.g. manifold.partition), got "
                f"{type(partition).__name__}; use set_partition() for joint names."
            )
        part = partition or self._partition or choose_partition(A, self._last_scale)
        dep = list(part.dependent)
        best = float(np.max(np.abs(h)))
        for _ in range(self._max_iter):
            if best <= self._tol:
                if self._partition is None:  # kept only on success
                    self._partition = part
                return q
            A2 = A[:, dep]
            try:
                A2inv = np.linalg.inv(A2)
            except np.linalg.LinAlgError:
                A2inv = np.full_like(A2, np.inf)
            singular = self._last_scale * math.sqrt(float(np.vdot(A2inv, A2inv)))
            if not singular <= self._sing_thr:
                raise SingularPartitionError(
                    f"A2 = dh/dq2 is singular during Newton at q = {np.round(q, 6).tolist()}, "
                    f"t = {t} (|G| |J_E| |A2^-1| = {singular:.3g}); the dependent joints "
                    f"{[self._robot.joint_names[i] for i in dep]} cannot move the end-effector "
                    "along the constraint there. Start away from the singularity or choose "
                    "another partition."
                )
            step = -(A2inv @ h)
            norm = float(np.max(np.abs(step)))
            if norm > self._max_step:
                step *= self._max_step / norm
            dq = np.zeros(self._nv)
            dq[dep] = step
            q = pin.integrate(self._model, q, dq)
            h, A = self._h_and_A(q, t)
            best = float(np.max(np.abs(h)))
        if best <= self._tol:
            if self._partition is None:
                self._partition = part
            return q
        raise ConvergenceError(
            f"Newton on h(q1, q2, t) = 0 did not converge in {self._max_iter} iterations at "
            f"t = {t}: residual max|h| = {best:.3g} > tol {self._tol:.1e} with dependent joints "
            f"{[self._robot.joint_names[i] for i in dep]}. The surface may be out of reach for "
            "these q1; start closer to the surface or use project()."
        )

    def project(
        self, q: npt.ArrayLike, t: float = 0.0, v: npt.ArrayLike | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Project an arbitrary configuration (and velocity) onto the manifold.

        The configuration moves by damped Gauss-Newton steps of least norm in all joints
        (``dq = -A^+ h``), so it lands near ``q``; the velocity is then corrected by the
        least-norm change that makes ``A v + h_t = 0`` (eqn 3.5').

        Returns:
            ``(q_on_manifold, v_admissible)``; ``v`` defaults to zero (then the result is
            ``-A^+ h_t``, the surface's own motion).

        Raises:
            ConvergenceError: no configuration near ``q`` satisfies the constraint (for
                example a plane out of reach); the message gives the remaining residual.
        """
        q_, t_ = as_vector(q, self._robot.nq, "q", hint=self._hint_q), as_real(t, "t", hint=_T_HINT)
        v_ = np.zeros(self._nv) if v is None else as_vector(v, self._nv, "v", hint=self._hint_v)
        return self._project(q_, t_, v_)

    def _project(self, q: FloatArray, t: float, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`project` on checked inputs."""
        h, A = self._h_and_A(q, t)
        res = float(np.max(np.abs(h)))
        for _ in range(self._max_iter * 4):
            if res <= self._tol:
                break
            step = -np.linalg.lstsq(A, h, rcond=None)[0]
            norm = float(np.max(np.abs(step)))
            if norm > self._max_step:
                step *= self._max_step / norm
            # backtracking on |h|
            alpha = 1.0
            while True:
                q_try = pin.integrate(self._model, q, alpha * step)
                h_try, A_try = self._h_and_A(q_try, t)
                r_try = float(np.max(np.abs(h_try)))
                if r_try < res or alpha < 1e-4:
                    break
                alpha *= 0.5
            if r_try >= res:
                break
            q, h, A, res = q_try, h_try, A_try, r_try
        if res > self._tol:
            self._h_and_A(q, t)
            G = np.asarray(
                self._constraint.jacobian(self._data.oMf[self._robot.ee_frame_id], t), dtype=float
            )
            s_vals = np.linalg.svd(G, compute_uv=False)
            rank = int(np.sum(s_vals > 1e-9 * max(float(s_vals[0]), 1e-300)))
            if rank < self._m:
                raise ConvergenceError(
                    f"the {self._m} constraint rows conflict at t = {t}: at q = "
                    f"{np.round(q, 6).tolist()} the residual stalled at max|h| = {res:.3g} "
                    f"(h = {np.round(h, 6).tolist()}) while G = dh/dchi has rank {rank} < m = "
                    f"{self._m}, so the rows cannot all be zero together (e.g. two parallel "
                    "planes at different offsets, or two surfaces that do not meet). Remove "
                    "the conflicting row or move the surfaces so that they intersect."
                )
            raise ConvergenceError(
                f"no configuration near the start satisfies the constraint at t = {t}: the "
                f"residual stalled at max|h| = {res:.3g} (tolerance {self._tol:.1e}) at q = "
                f"{np.round(q, 6).tolist()}. The surface is probably out of reach; move it or "
                "start the arm nearer to it."
            )
        state = self._robot.state_at(q, np.zeros(self._nv))
        terms = self._terms(state.placement, t, state.twist6)
        A = terms.G @ state.J6
        resid = A @ v + terms.h_t
        v = v - np.linalg.lstsq(A, resid, rcond=None)[0]
        check_finite(v, "projected v")
        return q, v

"""Task-space references on a contact surface, turned into joint references.

"Follow a path on the surface while holding a force": the user gives an end-effector path
on the surface (:mod:`motionforce.paths`), a time scaling (:mod:`motionforce.timing`) and
an orientation rule; :class:`TaskReference` turns it into ``q_D(t)``, ``qd_D(t)``,
``qdd_D(t)`` for :class:`~motionforce.MotionForceController` (whose error law, eqn 4.20,
then holds exactly in continuous mode).

Method (constrained inverse kinematics on the manifold, consistent to second order):

1. On a time grid (``grid_step``, plus the scaling's and path's breakpoints) the desired
   pose ``chi_D(t)`` is built: position ``p_D(t) = M_s(t) p(s(t))`` (``M_s`` the surface
   frame of a :class:`~motionforce.constraints.Moving` constraint, else the identity) and
   the orientation rule. Each ``chi_D`` is checked to lie on the surface
   (``|h(chi_D, t)| <= surface_tolerance``).
2. At each node, damped Gauss-Newton inverse kinematics solves the task equations
   (position, and 3 or 2 orientation rows) warm-started from the previous node; the
   redundancy left (7-DOF Panda, or the spin about a tool axis) is resolved by the posture
   objective: the least change from ``posture`` (default ``robot.q_ref``) in the task's
   null space, iterated to its constrained minimum.
3. Joint velocities and accelerations at the nodes come from 7-point finite differences
   along the grid (never across a breakpoint), and ``q_D(t)`` between nodes is the
   piecewise-quintic Hermite interpolant of ``(q, qd, qdd)``: C2, and ``qd_D``, ``qdd_D``
   are its exact derivatives.
4. Joint position and velocity limits of the URDF are checked at every node; a path that
   leaves the surface, leaves the workspace (IK does not converge) or crosses a limit is
   rejected before the run with :class:`~motionforce.errors.InvalidReferenceError` saying
   when and where.

Before ``t0`` and after ``t0 + duration`` the reference holds its end configuration.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ._validation import (
    ROBOT_HINT,
    FloatArray,
    as_array,
    as_positive,
    as_real,
    as_vector,
    require_instance,
)
from .constraints.base import Constraint
from .constraints.moving import Moving
from .errors import InvalidReferenceError
from .paths import Path
from .references import JointSample, MotionReference
from .robot import Robot
from .timing import QuinticScaling, TimeScaling

__all__ = ["IKSettings", "TaskReference"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

OrientationRule = Literal["normal", "fixed"] | Callable[[float, FloatArray], FloatArray]


@dataclass(frozen=True)
class IKSettings:
    """Settings of the node-wise inverse kinematics.

    Attributes:
        tolerance: task residual (m, rad) at which a node is accepted.
        posture_tolerance: norm of the null-space posture gradient at convergence.
        max_iterations: per node.
        max_step: largest joint step per iteration (rad or m).
        damping: Levenberg-Marquardt damping of the task step (0: none). The null-space
            projector of the posture step is always undamped, so the posture step cannot
            leak into the task.
    """

    tolerance: float = 1e-12
    posture_tolerance: float = 1e-9
    max_iterations: int = 200
    max_step: float = 0.2
    damping: float = 0.0


def _fd_weights(offsets: FloatArray, order: int) -> FloatArray:
    """Finite-difference weights of the ``order``-th derivative at 0 on ``offsets`` (units
    of the step): solves the Vandermonde system ``sum_j w_j x_j^k / k! = delta_{k,order}``."""
    n = offsets.size
    V = (
        np.vander(offsets, n, increasing=True).T
        / np.array([math.factorial(k) for k in range(n)])[:, None]
    )
    rhs = np.zeros(n)
    rhs[order] = 1.0
    return np.linalg.solve(V, rhs)


#: Monomial coefficients (rows: u^0..u^5) of the quintic Hermite basis functions for
#: (p0, h v0, h^2 a0, p1, h v1, h^2 a1) on ``u in [0, 1]``: the interpolant matches value,
#: first and second derivative at both ends of each interval.
_HERMITE = np.array(
    [
        [1.0, 0.0, 0.0, -10.0, 15.0, -6.0],
        [0.0, 1.0, 0.0, -6.0, 8.0, -3.0],
        [0.0, 0.0, 0.5, -1.5, 1.5, -0.5],
        [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
        [0.0, 0.0, 0.0, -4.0, 7.0, -3.0],
        [0.0, 0.0, 0.0, 0.5, -1.0, 0.5],
    ]
).T


def _hermite_coefficients(
    H: FloatArray,
    P0: FloatArray,
    V0: FloatArray,
    A0: FloatArray,
    P1: FloatArray,
    V1: FloatArray,
    A1: FloatArray,
) -> FloatArray:
    """Per-interval monomial coefficients ``c[i, k]`` (k = 0..5) of ``q(u)``, shape
    (intervals, 6, nv), from the Hermite data of each interval."""
    h = H[:, None]
    data = np.stack([P0, h * V0, h * h * A0, P1, h * V1, h * h * A1], axis=1)  # (n, 6, nv)
    return np.einsum("kj,njv->nkv", _HERMITE, data)


class TaskReference(MotionReference):
    """A joint reference that makes the end-effector follow a path on a surface.

    Args:
        robot: the arm.
        constraint: the contact surface (the path must lie on it).
        path: a :class:`~motionforce.paths.Path` or a callable ``s -> (3,)``, in the
            surface's frame (the moving frame of a ``Moving`` constraint).
        scaling: a :class:`~motionforce.timing.TimeScaling`, or a duration in s (quintic).
        orientation: ``"normal"`` (the tool axis along the surface's inward normal, spin
            about it free), ``"fixed"`` (the end-effector orientation at the start of the
            path, kept), or a callable ``(t, p) -> (3, 3)`` rotation (world from tool).
        tool_axis: the tool axis in the end-effector frame for ``"normal"``.
        q_start: a configuration near the path's start (IK warm start); default ``posture``.
        posture: redundancy objective, least change from this configuration.
        t0: start time, s.
        grid_step: IK grid spacing, s.
        surface_tolerance: largest ``|h(chi_D, t)|`` accepted (units of ``h``).
        check_limits: check joint position and velocity limits along the reference.
        limit_margin: rad (or m) kept from position limits.
        ik: :class:`IKSettings`.

    Raises:
        InvalidReferenceError: a path off the surface, outside the workspace, or crossing
            a joint limit (the message gives the time, the point and the joint).
    """

    def __init__(
        self,
        robot: Robot,
        constraint: Constraint,
        path: Path | Callable[[float], Any],
        scaling: TimeScaling | float,
        *,
        orientation: OrientationRule = "normal",
        tool_axis: npt.ArrayLike = (0.0, 0.0, 1.0),
        q_start: npt.ArrayLike | None = None,
        posture: npt.ArrayLike | None = None,
        t0: float = 0.0,
        grid_step: float = 5e-3,
        surface_tolerance: float = 1e-9,
        check_limits: bool = True,
        limit_margin: float = 0.0,
        ik: IKSettings | None = None,
    ) -> None:
        err = InvalidReferenceError
        require_instance(robot, Robot, "robot", error=err, hint=ROBOT_HINT)
        if not isinstance(constraint, Constraint):
            raise err(
                f"constraint must be a motionforce.constraints.Constraint, got "
                f"{type(constraint).__name__}; e.g. Plane(point, normal)."
            )
        if not (isinstance(path, Path) or callable(path)):
            raise err(
                f"path must be a motionforce.paths.Path or a callable s -> (3,), got "
                f"{type(path).__name__}; e.g. paths.line(start, end)."
            )
        if not isinstance(scaling, TimeScaling):
            duration = as_positive(
                scaling,
                "scaling",
                error=err,
                unit="s (a TimeScaling, or the duration of a quintic scaling)",
            )
            scaling = QuinticScaling(duration)
        if ik is not None and not isinstance(ik, IKSettings):
            raise err(f"ik must be an IKSettings or None, got {type(ik).__name__}.")
        self._robot = robot
        self._model = robot.model
        self._data = robot.model.createData()
        self._c = constraint
        self._path = path if isinstance(path, Path) else Path(path)
        self._scaling = scaling
        self._t0 = as_real(t0, "t0", error=err)
        self._ik = ik or IKSettings()
        if not (
            isinstance(orientation, str) and orientation in ("normal", "fixed")
        ) and not callable(orientation):
            raise InvalidReferenceError(
                "orientation must be 'normal', 'fixed' or a callable (t, p) -> R, got "
                f"{orientation!r}."
            )
        self._orientation = orientation
        ax = as_vector(tool_axis, 3, "tool_axis", error=err)
        ax_norm = float(np.linalg.norm(ax))
        if not ax_norm > 1e-12:
            raise err(
                f"tool_axis must be a non-zero direction in the end-effector frame, got "
                f"{ax.tolist()}; e.g. (0, 0, 1) for the flange's z axis."
            )
        self._axis = ax / ax_norm
        self._posture = (
            robot.q_ref
            if posture is None
            else as_vector(posture, robot.nq, "posture", error=err).copy()
        )
        q_init = (
            self._posture if q_start is None else as_vector(q_start, robot.nq, "q_start", error=err)
        )
        self._surface_tol = as_positive(surface_tolerance, "surface_tolerance", error=err)
        limit_margin = as_positive(limit_margin, "limit_margin", error=err, allow_zero=True)
        ws = robot.workspace  # task rows: only the workspace's coordinates
        self._pos_rows = [i for i, a in enumerate(("x", "y", "z")) if a in ws]
        self._rot_rows = [i for i, a in enumerate(("rx", "ry", "rz")) if a in ws]
        self._tilt_in_workspace = "rx" in ws and "ry" in ws
        self._R_fixed: FloatArray | None = None
        step = as_positive(grid_step, "grid_step", error=err, unit="s")
        self._build_grid(step)
        self._solve_nodes(np.array(q_init, dtype=float))
        self._differentiate()
        if check_limits:
            self._check_limits(float(limit_margin))

    # ------------------------------------------------------------------ desired pose
    @property
    def robot(self) -> Robot:
        """The arm the reference was built for."""
        return self._robot

    @property
    def constraint(self) -> Constraint:
        """The contact surface the path lies on (pass it to the controller, or use
        :meth:`MotionForceController.for_task <motionforce.MotionForceController.for_task>`)."""
        return self._c

    @property
    def duration(self) -> float:
        return self._scaling.duration

    @property
    def t0(self) -> float:
        return self._t0

    @property
    def nodes(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(t, q, qd, qdd)`` at the grid nodes (copies)."""
        return self._t.copy(), self._q.copy(), self._qd.copy(), self._qdd.copy()

    def desired_position(self, t: float) -> FloatArray:
        """``p_D(t)`` in the world, m."""
        s = self._scaling(min(max(t - self._t0, 0.0), self.duration))[0]
        p = self._path(s)
        if isinstance(self._c, Moving):
            M = self._c.motion.placement(t)
            return np.asarray(M.act(p), dtype=float)
        return p

    def _surface_normal(self, p: FloatArray, R: FloatArray, t: float) -> FloatArray:
        G = np.asarray(self._c.jacobian(pin.SE3(R, p), t), dtype=float)
        rows = [i for i, u in enumerate(self._c.unilateral) if u] or [0]
        n = G[rows[0], :3]
        nrm = float(np.linalg.norm(n))
        if nrm < 1e-12:
            raise InvalidReferenceError(
                f"the surface normal is undefined at p = {p.tolist()}, t = {t} (zero gradient "
                "of the constraint there, e.g. the centre of a sphere): move the path off that "
                "point, or use orientation='fixed'."
            )
        return n / nrm

    def desired_rotation(self, t: float, p: FloatArray, R_current: FloatArray) -> FloatArray | None:
        """Target rotation for ``"fixed"`` and callables; None for ``"normal"``."""
        rule = self._orientation
        if rule == "normal":
            return None
        if rule == "fixed":
            if self._R_fixed is None:
                self._R_fixed = np.array(R_current, dtype=float)
            return self._R_fixed
        if not callable(rule):  # pragma: no cover - validated in __init__
            raise InvalidReferenceError(f"unknown orientation rule {rule!r}")
        R = as_array(
            rule(t, p),
            (3, 3),
            f"the orientation function's value at t = {t}",
            error=InvalidReferenceError,
        )
        if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9):
            raise InvalidReferenceError(
                f"the orientation function returned a non-rotation at t = {t}: {R.tolist()}; "
                "it must return a 3x3 rotation matrix (orthonormal, det +1), world from tool."
            )
        return R

    # ------------------------------------------------------------------ grid
    def _build_grid(self, step: float) -> None:
        T = self.duration
        bps = list(self._scaling.breakpoints)
        for sb in self._path.breakpoints:  # path breakpoints: invert s(t) by bisection
            lo, hi = 0.0, T
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                if self._scaling(mid)[0] < sb:
                    lo = mid
                else:
                    hi = mid
            bps.append(0.5 * (lo + hi))
        bps = sorted(b for b in bps if 0.0 < b < T)
        # segments between breakpoints, each with its own uniform grid
        edges = [0.0, *bps, T]
        times: list[float] = []
        seg_id: list[int] = []
        for k in range(len(edges) - 1):
            a, b = edges[k], edges[k + 1]
            m = max(math.ceil((b - a) / step), 6)
            ts = np.linspace(a, b, m + 1)
            if k > 0:
                ts = ts[1:]  # the breakpoint node is stored once, with the segment before it
            times.extend(ts.tolist())
            seg_id.extend([k] * len(ts))
        self._t = np.array(times) + self._t0
        self._seg = np.array(seg_id)
        self._edges = np.array(edges) + self._t0

    # ------------------------------------------------------------------ IK
    def _task(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Residual (k,), task Jacobian (k, nv) and the EE position at ``q``."""
        model, data, fid = self._model, self._data, self._robot.ee_frame_id
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        M = data.oMf[fid]
        p, R = np.array(M.translation), np.array(M.rotation)
        J6 = np.reshape(pin.computeFrameJacobian(model, data, q, fid, _LWA), (6, model.nv))
        pD = self.desired_position(t)
        pos = self._pos_rows
        res = [(p - pD)[pos]]
        jac = [J6[pos]]
        Rd = self.desired_rotation(t, pD, R)
        if Rd is None and not self._tilt_in_workspace:
            pass  # a planar workspace has no tilt: the "normal" rule adds no rows
        elif Rd is None:  # tool axis along the inward normal: two rows t_i . (R a) = 0
            n_in = -self._surface_normal(pD, R, t)
            e = np.eye(3)[int(np.argmin(np.abs(n_in)))]
            t1 = e - (e @ n_in) * n_in
            t1 /= np.linalg.norm(t1)
            t2 = np.cross(n_in, t1)
            Ra = R @ self._axis
            if float(Ra @ n_in) <= 0.0:
                raise InvalidReferenceError(
                    f"the tool axis points away from the surface at t = {t:.4g} s "
                    f"(cos = {float(Ra @ n_in):.3g}); start (q_start) with the tool facing the "
                    "surface."
                )
            res.append(np.array([t1 @ Ra, t2 @ Ra]))
            # d/dt (t_i . R a) = omega . (R a x t_i)
            jac.append(np.vstack([np.cross(Ra, t1), np.cross(Ra, t2)]) @ J6[3:])
        else:
            E = R @ Rd.T
            rot = self._rot_rows
            res.append(np.asarray(pin.log3(E), dtype=float)[rot])
            jac.append((np.asarray(pin.Jlog3(E), dtype=float) @ E.T @ J6[3:])[rot])
        return np.concatenate(res), np.vstack(jac), p

    def _solve_node(self, q: FloatArray, t: float) -> FloatArray:
        ik = self._ik
        model = self._model
        for _ in range(ik.max_iterations):
            r, J, p = self._task(q, t)
            JJt = J @ J.T
            k = JJt.shape[0]
            if np.linalg.cond(JJt) > 1e14:
                raise InvalidReferenceError(
                    f"the task Jacobian is singular at t = {t:.4g} s near the point "
                    f"{np.round(self.desired_position(t), 6).tolist()} m (end-effector at "
                    f"{np.round(p, 6).tolist()}): the arm is at a singularity or cannot realise "
                    f"the {k} task rows (workspace {list(self._robot.workspace)}). Start from "
                    "another q_start or change the orientation rule."
                )
            try:
                y = np.linalg.solve(JJt + ik.damping * np.eye(k), r)
            except np.linalg.LinAlgError:
                break
            dq_task = -J.T @ y
            # null-space posture step: least change from the posture in the task null space
            try:
                JJt_inv_J = np.linalg.solve(JJt, J)
            except np.linalg.LinAlgError:
                break
            N = np.eye(model.nv) - J.T @ JJt_inv_J
            grad = pin.difference(model, q, self._posture)
            dq_post = N @ grad
            res_norm = float(np.max(np.abs(r)))
            post_norm = float(np.max(np.abs(dq_post)))
            if res_norm <= ik.tolerance and post_norm <= ik.posture_tolerance:
                return q
            dq = dq_task + dq_post
            big = float(np.max(np.abs(dq)))
            if big > ik.max_step:
                dq *= ik.max_step / big
            q = pin.integrate(model, q, dq)
        r, _, p = self._task(q, t)
        raise InvalidReferenceError(
            f"the path leaves the workspace at t = {t:.4g} s: inverse kinematics did not reach "
            f"the point {np.round(self.desired_position(t), 6).tolist()} m (residual "
            f"{float(np.max(np.abs(r))):.3g}, end-effector at {np.round(p, 6).tolist()}). "
            "Move the path closer to the robot or give a better q_start."
        )

    def _solve_nodes(self, q: FloatArray) -> None:
        qs = []
        for t in self._t:
            pD = self.desired_position(float(t))
            self._check_on_surface(q, float(t), pD)
            q = self._solve_node(q, float(t))
            self._check_on_surface_pose(q, float(t))
            qs.append(q.copy())
        self._q_nodes = np.array(qs)
        # tangent coordinates along the grid (continuous joints unwrap)
        x = np.zeros((len(qs), self._model.nv))
        for i in range(1, len(qs)):
            x[i] = x[i - 1] + pin.difference(self._model, qs[i - 1], qs[i])
        self._x = x
        self._q = self._q_nodes

    def _check_on_surface(self, q: FloatArray, t: float, pD: FloatArray) -> None:
        model, data, fid = self._model, self._data, self._robot.ee_frame_id
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        R = np.array(data.oMf[fid].rotation)
        Rd = self.desired_rotation(t, pD, R)
        h = np.asarray(self._c.value(pin.SE3(R if Rd is None else Rd, pD), t), dtype=float)
        rows = [i for i, u in enumerate(self._c.unilateral) if u] if Rd is None else range(h.size)
        bad = max((abs(float(h[i])) for i in rows), default=0.0)
        if bad > self._surface_tol:
            raise InvalidReferenceError(
                f"the path leaves the surface at t = {t:.4g} s: the point "
                f"{np.round(pD, 6).tolist()} m has |h| = {bad:.3g} > {self._surface_tol:.1e}. "
                "Give a path on the surface "
                "(see motionforce.paths) in the surface's frame."
            )

    def _check_on_surface_pose(self, q: FloatArray, t: float) -> None:
        model, data, fid = self._model, self._data, self._robot.ee_frame_id
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        h = np.asarray(self._c.value(data.oMf[fid], t), dtype=float)
        if float(np.max(np.abs(h))) > max(self._surface_tol, 1e3 * self._ik.tolerance):
            raise InvalidReferenceError(
                f"at t = {t:.4g} s the pose the path asks for violates the constraint (|h| = "
                f"{float(np.max(np.abs(h))):.3g}): the orientation rule and the constraint "
                "disagree (e.g. 'fixed' orientation with a tilt-constraining FlatFaceOnPlane)."
            )

    # ------------------------------------------------------------------ derivatives
    def _differentiate(self) -> None:
        """Node derivatives by 7-point differences inside each smooth segment, and the
        per-interval Hermite data (a breakpoint node has one set per side)."""
        t, x, seg = self._t, self._x, self._seg
        nv = x.shape[1]
        starts, P0, V0, A0, P1, V1, A1, H = [], [], [], [], [], [], [], []
        qd_nodes = np.zeros_like(x)
        for k in range(len(self._edges) - 1):
            idx = np.nonzero(seg == k)[0]
            if k > 0:  # the breakpoint node ends segment k-1 and starts segment k
                idx = np.concatenate([[idx[0] - 1], idx])
            m = len(idx)
            h = float(t[idx[1]] - t[idx[0]])
            width = min(7, m)
            d1 = np.zeros((m, nv))
            d2 = np.zeros((m, nv))
            for j in range(m):
                lo = min(max(j - width // 2, 0), m - width)
                offs = (np.arange(lo, lo + width) - j).astype(float)
                block = x[idx[lo : lo + width]]
                d1[j] = (_fd_weights(offs, 1) / h) @ block
                d2[j] = (_fd_weights(offs, 2) / (h * h)) @ block
            qd_nodes[idx] = d1
            for j in range(m - 1):
                starts.append(t[idx[j]])
                H.append(float(t[idx[j + 1]] - t[idx[j]]))
                P0.append(x[idx[j]])
                V0.append(d1[j])
                A0.append(d2[j])
                P1.append(x[idx[j + 1]])
                V1.append(d1[j + 1])
                A1.append(d2[j + 1])
        H_arr = np.array(H)
        self._P0, self._V0, self._A0 = np.array(P0), np.array(V0), np.array(A0)
        self._P1, self._V1, self._A1 = np.array(P1), np.array(V1), np.array(A1)
        # at a breakpoint the two one-sided velocity estimates agree to the FD error; use
        # their mean on both sides so that q_D is exactly C1 (qdd_D may jump there)
        for i in range(1, len(starts)):  # consecutive intervals share their node
            if not np.array_equal(self._V1[i - 1], self._V0[i]):
                mean = 0.5 * (self._V1[i - 1] + self._V0[i])
                self._V1[i - 1] = mean
                self._V0[i] = mean
        coeffs = _hermite_coefficients(
            H_arr, self._P0, self._V0, self._A0, self._P1, self._V1, self._A1
        )
        # the sample's one product: powers (1, u, .., u^5) (6,) times [c, c' / h, c'' / h^2]
        # (6, 3 nv) of the interval, c' and c'' the coefficients of dq/du and d2q/du2
        deg = np.arange(6.0)
        shift1 = np.diag(deg[1:], 1)  # (c')_j = (j + 1) c_{j+1}
        shift2 = np.diag(deg[2:] * deg[1:-1], 2)  # (c'')_j = (j + 2)(j + 1) c_{j+2}
        self._rows = [
            np.hstack([c, (shift1 @ c) / h, (shift2 @ c) / (h * h)])
            for c, h in zip(coeffs, H, strict=True)
        ]
        self._starts_list: list[float] = [float(x) for x in starts]
        self._H_list: list[float] = H
        self._span = (float(self._t[0]), float(self._t[-1]))
        self._qd = qd_nodes
        # node accelerations (right-sided at breakpoints) for inspection
        self._qdd = np.vstack([self._A0, self._A1[-1:]])

    # ------------------------------------------------------------------ limits
    def _check_limits(self, margin: float) -> None:
        model = self._model
        lo = np.array(model.lowerPositionLimit, dtype=float)
        hi = np.array(model.upperPositionLimit, dtype=float)
        vmax = np.array(model.velocityLimit, dtype=float)
        names = self._robot.joint_names
        for jid in range(1, model.njoints):
            j = model.joints[jid]
            if j.nq != 1 or j.nv != 1:
                continue
            iq, iv = j.idx_q, j.idx_v
            if not (np.isfinite(lo[iq]) and np.isfinite(hi[iq]) and hi[iq] - lo[iq] < 1e9):
                continue
            qs = self._q_nodes[:, iq]
            bad = np.nonzero((qs < lo[iq] + margin) | (qs > hi[iq] - margin))[0]
            if bad.size:
                i = int(bad[0])
                where = np.round(self.desired_position(self._t[i]), 4).tolist()
                raise InvalidReferenceError(
                    f"the reference crosses the position limit of joint {names[jid - 1]!r} at t = "
                    f"{self._t[i]:.4g} s (q = {qs[i]:.4g}, limits [{lo[iq]:.4g}, {hi[iq]:.4g}] "
                    f"with margin {margin}) near the point {where} m. Move or shorten the path, "
                    "pick another q_start (another IK branch), or pass check_limits=False to "
                    "accept it."
                )
            if vmax[iv] > 0:
                badv = np.nonzero(np.abs(self._qd[:, iv]) > vmax[iv])[0]
                if badv.size:
                    i = int(badv[0])
                    raise InvalidReferenceError(
                        f"the reference exceeds the velocity limit of joint {names[jid - 1]!r} at "
                        f"t = {self._t[i]:.4g} s (|qd| = {abs(self._qd[i, iv]):.4g} > "
                        f"{vmax[iv]:.4g} rad/s); slow the path down (longer duration)."
                    )

    # ------------------------------------------------------------------ sampling
    def sample(self, t: float) -> JointSample:
        """``(q_D, qd_D, qdd_D)`` at ``t`` (quintic Hermite between grid nodes).

        Raises:
            InvalidReferenceError: ``t`` outside ``[t0, t0 + duration]`` on a moving
                surface (the reference is only defined while the path is followed).
        """
        t = as_real(t, "t", error=InvalidReferenceError)
        first, last = self._span
        if t <= first or t >= last:
            if isinstance(self._c, Moving) and not (first - 1e-12 <= t <= last + 1e-12):
                raise InvalidReferenceError(
                    f"t = {t} s is outside the reference's window [{first}, {last}] s: on a "
                    "moving surface the end-effector must keep moving with it; give a longer "
                    "duration (or a later t0)."
                )
            # a stationary surface: the reference rests at its ends
            zero = np.zeros(self._model.nv)
            if t < first or t > last:
                q_end = self._q_nodes[0] if t < first else self._q_nodes[-1]
                return JointSample(q_end.copy(), zero, zero.copy())
            if t == first:
                return JointSample(self._q_nodes[0].copy(), self._V0[0].copy(), self._A0[0].copy())
            return JointSample(self._q_nodes[-1].copy(), self._V1[-1].copy(), self._A1[-1].copy())
        starts = self._starts_list
        i = bisect.bisect_right(starts, t) - 1
        u = (t - starts[i]) / self._H_list[i]
        u2 = u * u
        u3 = u2 * u
        # q(u) = sum_k c_k u^k on this interval (quintic Hermite, precomputed coefficients)
        xva = np.array((1.0, u, u2, u3, u3 * u, u3 * u2)).dot(self._rows[i])
        nv = self._model.nv
        q = pin.integrate(self._model, self._q_nodes[0], xva[:nv])
        return JointSample(q, xva[nv : 2 * nv], xva[2 * nv :])

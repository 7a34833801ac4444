"""The contact law of the package's plant, written once: rigid or compliant contact, friction.

:class:`ContactDynamics` computes the plant's terms at one ``(q, v, t)``
(:meth:`ContactDynamics.terms`) and solves the dynamics for a torque that may be affine in
the measured wrench (:meth:`ContactDynamics.solve`). The plant
:class:`~motionforce.plants.pinocchio.PinocchioPlant` integrates it (fixed-step RK4,
zero-order-hold torque); :class:`~motionforce.Simulator` steps a ``PinocchioPlant`` in its
sampled mode and solves the same ``ContactDynamics`` at every RK4 stage of its continuous
mode. Frames, units and signs per :mod:`motionforce.conventions`; the contact
models are those of :mod:`motionforce.contact_models`.

**Dynamics.** With ``A = G J6`` (m x nv) the constraint Jacobian, the contact wrench ON the
surface ``omega_c`` and the reaction ``-omega_c`` on the robot at the end-effector frame
origin::

    D qdd + H = tau - A' lambda + J_lin' f_fr + tau_known

Rigid rows ``R`` (every row with :class:`~motionforce.contact_models.RigidContact`; the
bilateral rows with :class:`~motionforce.contact_models.CompliantContact`) are held by their
multipliers ``lambda_R``: ``A_R qdd = -gamma_R - 2 a hdot_R - a^2 h_R`` (Baumgarte rate
``a``). Compliant surface rows ``C`` carry the known Kelvin-Voigt force ``F_i = max(0, k d_i
+ c d_i')`` while the tool touches (``d_i > 0``) and ``F_i = 0`` above the surface
(``d_i <= 0``, whatever ``d_i'``: no damper force at a distance), ``d_i = -h_i / g_i`` with
``g_i = |dh_i/dp|``, i.e. the known multiplier ``lambda_i = -F_i / g_i`` (the pressing force
is ``-lambda_i g_i``, as for a rigid row).

**Friction** (``J_lin`` the linear rows of the frame Jacobian, ``n_i = (dh_i/dp) / g_i`` the
outward normal, ``v_t,i`` the sliding velocity of the end-effector origin relative to the
surface, tangent to row ``i``, ``s_i = v_t,i / sqrt(|v_t,i|^2 + v_s^2)``). The friction
force on the end-effector is ``f_fr = sum_i -(mu F_n,i s_i + b v_t,i)`` over the surface
rows in contact. It acts at the end-effector frame origin, which the package's constraints
put on the surface (a tool whose contact point is elsewhere should put its frame there). The
sliding direction is known from the state, so on a rigid surface row ``F_n,i = -g_i
lambda_i`` makes the friction LINEAR in the multipliers::

    f_fr = F lambda_R + f_0,    F[:, j] = mu g_j s_j  (rigid surface rows j),
    f_0  = -sum_i b v_t,i - sum_(i in C) mu F_i s_i

and the KKT system keeps its size, with the friction columns added to ``A'``::

    [[D, A_R' - J_lin' F], [A_R, 0]] [qdd; lambda_R] = [tau - H + tau_0; rhs_R]
    tau_0 = J_lin' f_0 - A_C' lambda_C

The wrench ON the surface is affine in ``lambda_R`` too: ``omega_c = W lambda_R + w_0`` with
``W = G_wR' - E_w F`` and ``w_0 = G_wC' lambda_C - E_w f_0`` (``E_w`` picks the workspace
rows of a linear force). **Closing the force loop**: a controller torque affine in the
measured wrench, ``tau = tau_free + B omega_c`` (eqn 4.24), gives
``qdd = a_0 + C lambda_R`` with ``a_0 = D^-1 (tau_free + B w_0 - H + tau_0)`` and
``C = D^-1 (B W - A_R' + J_lin' F)``; the constraint rows then give the linear system
``(A_R C) lambda_R = rhs_R - A_R a_0`` (Schur complement; not symmetric with friction), which
is solved exactly.

A rigid surface row that pulls (``lambda_i > 0``, reported by the contact check) would get
a friction of the opposite sign from this linear law; the check reports it first.

**Moving surfaces** (:class:`~motionforce.constraints.Moving`): the slip is relative to the
velocity of the surface point under the end-effector origin, from the outermost motion
``M_s(t)``; other time-varying constraints slip relative to the world.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, cast

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import FloatArray, as_positive
from ..constraints.base import Constraint
from ..constraints.moving import Moving
from ..contact_models import CompliantContact, ContactModel, Friction, RigidContact
from ..errors import SimulationError, SimulationOptionError
from ..manifold import ManifoldState
from ..robot import Robot, RobotState

__all__ = [
    "BoolArray",
    "ContactDynamics",
    "ContactSolution",
    "ContactSummary",
    "LiftOffCounter",
    "PlantTerms",
    "rk4_stable",
]

_OPT = SimulationOptionError
#: A boolean array (per constraint row).
BoolArray = npt.NDArray[np.bool_]


def rk4_stable(z: complex) -> bool:
    """True when ``h lambda = z`` lies in RK4's absolute-stability region, ``|R(z)| <= 1``."""
    r = 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))
    return abs(r) <= 1.0 + 1e-12


# ---------------------------------------------------------------------- records
@dataclass(slots=True)
class PlantTerms:
    """The plant's dynamics and contact terms at one ``(q, v, t)`` (see the module docstring).

    A plain record (treat it as read-only); arrays may be read-only views into the plant's
    (or the controller's) state, valid until its next update. Shapes: ``nv`` velocities,
    ``m`` constraint rows (0 without a surface), ``r`` rigid rows, ``k`` workspace axes.

    Attributes:
        t: time, s.
        H: Coriolis, centrifugal and gravity torques (nv,).
        Minv: ``D^-1`` (nv, nv), from Pinocchio's Cholesky factorisation in the plant's Data.
        position: end-effector origin in the world (3,), m.
        A: constraint Jacobian ``G J6`` (m, nv).
        rhs: ``-gamma - 2 a hdot - a^2 h`` (m,).
        G_w: workspace columns of ``G`` (m, k).
        h: constraint residual (m,); hdot: its rate (m,).
        A_R, rhs_R: the rigid rows of ``A`` and ``rhs`` (r, nv), (r,).
        W: wrench ON the surface per rigid multiplier (k, r) (``G_wR'`` without friction).
        Abar: ``A_R - F' J_lin`` (r, nv): the KKT's force columns are ``Abar'``.
        tau0: known generalised contact force on the robot (nv,), or None (zero).
        w0: known part of the wrench ON the surface (k,), or None (zero).
        F: friction per rigid multiplier, force on the end-effector (3, r), or None.
        f0: known friction force on the end-effector (3,), or None.
        lam_known: multipliers of the compliant rows (m,) (zero on rigid rows), or None.
        depth: first-order penetration ``-h_i / g_i`` of each row (m,), m (meaningful on
            surface rows), or None.
    """

    t: float
    H: FloatArray
    Minv: FloatArray
    position: FloatArray
    A: FloatArray
    rhs: FloatArray
    G_w: FloatArray
    h: FloatArray
    hdot: FloatArray
    A_R: FloatArray
    rhs_R: FloatArray
    W: FloatArray
    Abar: FloatArray
    tau0: FloatArray | None = None
    w0: FloatArray | None = None
    F: FloatArray | None = None
    f0: FloatArray | None = None
    lam_known: FloatArray | None = None
    depth: FloatArray | None = None


class ContactSolution(NamedTuple):
    """The dynamics solved for one torque law (see :meth:`ContactDynamics.solve`).

    Fields:

    - ``qdd``: joint acceleration (nv,).
    - ``lam``: multipliers of all rows (m,): solved on rigid rows, the spring's on compliant
      rows (``omega_c = G_w' lambda`` without friction).
    - ``wrench``: contact wrench ON the surface (k,), workspace components, N and N m
      (friction included).
    - ``tau``: the torque applied, ``tau_free + B omega_c`` (nv,).
    """

    qdd: FloatArray
    lam: FloatArray
    wrench: FloatArray
    tau: FloatArray


class ContactSummary(NamedTuple):
    """The contact's figures at one instant (:meth:`ContactDynamics.summary`).

    Fields:

    - ``in_contact``: a surface row presses (compliant: its spring force is positive;
      rigid: it does not pull beyond ``pull_tolerance``); False without a surface.
    - ``penetration``: deepest first-order penetration ``-h_i / g_i`` over surface rows, m
      (negative: apart; ``-inf`` without a surface row).
    - ``normal_force``: total pressing force over surface rows, N.
    - ``friction``: friction part of the wrench ON the surface (k,), N.
    """

    in_contact: bool
    penetration: float
    normal_force: float
    friction: FloatArray


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


# ---------------------------------------------------------------------- the law
class ContactDynamics:
    """The plant's contact dynamics: terms at ``(q, v, t)`` and their exact solve.

    Owns the plant's :class:`~motionforce.RobotState` (and ``pinocchio.Data``), where it
    factorises the mass matrix; it never writes a controller's state.

    Args:
        robot: the plant's arm.
        constraint: the real surface, or None (free motion).
        contact: :class:`~motionforce.contact_models.RigidContact` (default) or
            :class:`~motionforce.contact_models.CompliantContact`.
        friction: :class:`~motionforce.contact_models.Friction`, or None (frictionless).
        baumgarte: rate ``a`` (1/s, >= 0) of the rigid rows' stabilisation.
        pull_tolerance: pull (N) a rigid surface row may carry before :meth:`check` says
            the contact is lost.
        residual_limit: largest ``|h|`` of a rigid row before :meth:`check` complains.

    Raises:
        SimulationOptionError: an option of the wrong type or out of range.
    """

    def __init__(
        self,
        robot: Robot,
        constraint: Constraint | None = None,
        *,
        contact: ContactModel | None = None,
        friction: Friction | None = None,
        baumgarte: float = 20.0,
        pull_tolerance: float = 1e-9,
        residual_limit: float = 1e-6,
    ) -> None:
        if not isinstance(robot, Robot):
            raise SimulationOptionError(
                f"robot must be a motionforce Robot, got {type(robot).__name__}. Load it with "
                "Robot.from_urdf(...)."
            )
        if constraint is not None and not isinstance(constraint, Constraint):
            raise SimulationOptionError(
                f"constraint must be a motionforce Constraint or None, got {constraint!r} (type "
                f"{type(constraint).__name__}). Pass e.g. constraints.Plane(point, normal)."
            )
        contact = RigidContact() if contact is None else contact
        if not isinstance(contact, RigidContact | CompliantContact):
            raise SimulationOptionError(
                f"contact must be RigidContact() or CompliantContact(stiffness, damping), got "
                f"{contact!r} (type {type(contact).__name__}). Pass e.g. "
                "contact=CompliantContact(stiffness=1e5, damping=100.0)."
            )
        if friction is not None and not isinstance(friction, Friction):
            raise SimulationOptionError(
                f"friction must be Friction(mu, viscous, slip_velocity) or None, got "
                f"{friction!r} (type {type(friction).__name__}). Pass e.g. "
                "friction=Friction(mu=0.1)."
            )
        self._a = as_positive(
            baumgarte, "baumgarte", allow_zero=True, what="the constraint stabilisation rate "
            "in 1/s", hint="Pass e.g. baumgarte=20.0, or 0.0 to disable it.", error=_OPT,
        )  # fmt: skip
        self._pull_tol = as_positive(
            pull_tolerance, "pull_tolerance", allow_zero=True, unit="N",
            what="the largest admissible pull on the surface", example="1e-9", error=_OPT,
        )  # fmt: skip
        self._res_lim = as_positive(
            residual_limit, "residual_limit", what="the largest admissible max|h|",
            example="1e-6", error=_OPT,
        )  # fmt: skip
        self._robot = robot
        self._model = robot.model
        self._state = robot.create_state()
        self._data = self._state.data
        self._contact = contact
        self._friction = friction if friction is not None and friction.active else None
        self._k = robot.workspace_dim
        self._rows = robot.workspace_rows.astype(int)
        lin = [j for j, r in enumerate(self._rows) if r < 3]
        self._lin_ws = np.array(lin, dtype=int)  # workspace indices of linear axes
        self._lin_ax = self._rows[self._lin_ws]  # their axes 0..2
        n_lin = len(lin)
        contiguous = lin == list(range(n_lin))
        self._lin_cols: slice | npt.NDArray[np.intp] = (
            slice(0, n_lin) if contiguous else self._lin_ws
        )
        self._zero_k = np.zeros(self._k)
        self._zero_k.flags.writeable = False
        self._E_w = np.zeros((self._k, 3))  # picks the workspace rows of a linear force
        self._E_w[self._lin_ws, self._lin_ax] = 1.0
        self._set_constraint(constraint)

    def _set_constraint(self, constraint: Constraint | None) -> None:
        self._constraint = constraint
        m = 0 if constraint is None else int(constraint.dim)
        self._m = m
        uni = np.array(constraint.unilateral if constraint else (), dtype=bool).reshape(m)
        self._unilateral = uni
        self._has_uni = bool(np.any(uni))
        self._all_uni = bool(np.all(uni))
        compliant = self._contact.compliant
        self._rigid = np.flatnonzero(~uni) if compliant else np.arange(m)
        self._soft = np.flatnonzero(uni) if compliant else np.zeros(0, dtype=int)
        self._all_rigid = not compliant or not np.any(uni)
        self._rigid_uni = uni[self._rigid]
        self._plain = self._all_rigid and self._friction is None
        self._moving = constraint if isinstance(constraint, Moving) else None
        nv = self._model.nv
        self._no_rows = (np.zeros(0), np.zeros((0, nv)), np.zeros((0, self._k)))
        self._empty_rows = (np.zeros((0, nv)), np.zeros(0), np.zeros((self._k, 0)))
        self._uni_f = uni.astype(float)
        self._mu_uni = self._uni_f * (self._friction.mu if self._friction else 0.0)

    # ------------------------------------------------------------------ properties
    @property
    def robot(self) -> Robot:
        """The plant's arm."""
        return self._robot

    @property
    def constraint(self) -> Constraint | None:
        """The surface now (None after :meth:`remove_surface`)."""
        return self._constraint

    @property
    def contact(self) -> ContactModel:
        """The normal-contact model."""
        return self._contact

    @property
    def friction(self) -> Friction | None:
        """The friction model (None: frictionless, or both coefficients zero)."""
        return self._friction

    @property
    def m(self) -> int:
        """Number of constraint rows now."""
        return self._m

    @property
    def compliant(self) -> bool:
        """True when the surface rows are Kelvin-Voigt springs."""
        return bool(self._contact.compliant)

    @property
    def rigid_rows(self) -> npt.NDArray[np.intp]:
        """Indices of the rows held rigidly by multipliers."""
        return self._rigid

    @property
    def state(self) -> RobotState:
        """The plant's own RobotState (updated by :meth:`terms`)."""
        return self._state

    def remove_surface(self) -> None:
        """No surface from now on (the table disappears)."""
        self._set_constraint(None)

    def kernel_options(self) -> dict[str, Any]:
        """The options of the compiled twin of this law (``motionforce/_ext/plant.hpp``,
        :mod:`motionforce._compiled_plant`): frame, workspace rows, Baumgarte rate, contact
        model, unilateral rows, friction and the check's tolerances."""
        fr = self._friction
        cm = self._contact
        return {
            "frame": int(self._robot.ee_frame_id),
            "rows": self._rows.astype(float),
            "baumgarte": float(self._a),
            "compliant": bool(cm.compliant),
            "stiffness": float(getattr(cm, "stiffness", 0.0)),
            "damping": float(getattr(cm, "damping", 0.0)),
            "unilateral": self._unilateral.astype(float),
            "friction": fr is not None,
            "mu": 0.0 if fr is None else float(fr.mu),
            "viscous": 0.0 if fr is None else float(fr.viscous),
            "slip_velocity": 0.0 if fr is None else float(fr.slip_velocity),
            "pull_tolerance": float(self._pull_tol),
            "residual_limit": float(self._res_lim),
        }

    # ------------------------------------------------------------------ terms
    def terms(
        self,
        q: FloatArray,
        v: FloatArray,
        t: float,
        shared: tuple[RobotState, ManifoldState | None] | None = None,
    ) -> PlantTerms:
        """The plant's terms at ``(q, v, t)``.

        ``shared`` is ``(state, manifold_state)`` a controller has just computed at this
        very ``(q, v, t)`` for this robot and this constraint: the Pinocchio and constraint
        terms are then read from them (read-only) instead of computed twice; the mass
        matrix is copied into the plant's own Data for the factorisation.
        """
        model, data = self._model, self._data
        ms = None if shared is None else shared[1]
        if shared is not None and (ms is not None or not self._m):
            st = shared[0]
            data.M[:, :] = st.D
        else:
            st = self._state.update(q, v)
            ms = None
        pin.cholesky.decompose(model, data)
        Minv = pin.cholesky.computeMinv(model, data)
        if not self._m:
            h0, A0, G0 = self._no_rows
            return PlantTerms(t, st.H, Minv, st.position, A0, h0, G0, h0, h0, A0, h0, G0.T, A0)
        if ms is not None:
            G, A, G_w, h, h_t, gamma = ms.G, ms.A, ms.G_w, ms.h, ms.h_t, ms.gamma
        else:
            c = self._constraint
            if c is None:  # pragma: no cover - _m > 0 implies a constraint
                raise SimulationError("internal: constraint rows without a constraint")
            ct = c.evaluate(st.placement, t, st.twist6)
            G, h, h_t = ct.G, ct.h, ct.h_t
            A = G @ st.J6
            gamma = G @ st.drift6 + ct.drift
            G_w = G if self._k == 6 else G[:, self._rows]
        hdot = A @ v + h_t
        rhs = -gamma - 2 * self._a * hdot - self._a**2 * h
        if self._plain:
            return PlantTerms(t, st.H, Minv, st.position, A, rhs, G_w, h, hdot, A, rhs, G_w.T, A)
        return self._contact_terms(t, st, Minv, G, A, rhs, G_w, h, hdot)

    def _contact_terms(
        self,
        t: float,
        st: RobotState,
        Minv: FloatArray,
        G: FloatArray,
        A: FloatArray,
        rhs: FloatArray,
        G_w: FloatArray,
        h: FloatArray,
        hdot: FloatArray,
    ) -> PlantTerms:
        """Terms with compliant rows and/or friction (see the module docstring).

        Written with whole-row arrays weighted by precomputed row masks (few small numpy
        operations per call): with a rigid contact every row is rigid; with a compliant one
        the surface rows are springs and the (bilateral) rigid rows carry no friction.
        """
        J_lin = st.J6[:3]
        Gl = G[:, :3]
        g = np.sqrt(np.einsum("ij,ij->i", Gl, Gl))
        inv_g = 1.0 / np.maximum(g, 1e-12)
        depth = -h * inv_g
        fr = self._friction
        vt = inv_nrm = None
        if fr is not None:
            v_rel = st.twist6[:3]
            mv = self._moving
            if mv is not None:
                Ms, vel, _ = mv.motion.state(t)
                v_rel = v_rel - vel[:3] - _cross(vel[3:], st.position - Ms.translation)
            n = Gl * inv_g[:, None]
            vt = v_rel - (n @ v_rel)[:, None] * n  # (m, 3) sliding velocity per row
            inv_nrm = 1.0 / np.sqrt(np.einsum("ij,ij->i", vt, vt) + fr.slip_velocity**2)
        if not self._contact.compliant and fr is not None and vt is not None:
            # (a rigid contact comes here only with friction: the plain path has none)
            # F[:, j] = mu g_j s_j on surface rows; f_0 = -b sum_j v_t,j
            F = (vt * (self._mu_uni * g * inv_nrm)[:, None]).T
            f0 = -fr.viscous * (self._uni_f @ vt)
            W = G_w.T - self._E_w @ F
            Abar = A - F.T @ J_lin
            return PlantTerms(
                t, st.H, Minv, st.position, A, rhs, G_w, h, hdot, A, rhs, W, Abar,
                tau0=J_lin.T @ f0, w0=-(self._E_w @ f0), F=F, f0=f0, depth=depth,
            )  # fmt: skip
        cm = cast(CompliantContact, self._contact)
        # Kelvin-Voigt on surface rows: F_i = max(0, k d_i + c d_i') where the tool touches
        # (d_i > 0), zero above the surface (d_i = -h_i / g_i <= 0): the damper acts only in
        # contact, never on an approaching tool at a distance
        kv = cm.stiffness * depth - cm.damping * hdot * inv_g
        force = self._uni_f * np.where(depth > 0.0, np.maximum(0.0, kv), 0.0)
        lam_known = -force * inv_g
        f0 = np.zeros(3)
        if fr is not None and vt is not None and inv_nrm is not None:
            touching = (force > 0.0).astype(float)
            f0 = -(fr.mu * force * inv_nrm) @ vt - fr.viscous * (touching @ vt)
        R = self._rigid
        tau0 = J_lin.T @ f0 - A.T @ lam_known
        w0 = G_w.T @ lam_known - self._E_w @ f0
        if R.size:
            A_R, rhs_R = A[R], rhs[R]
            W = G_w[R].T
        else:
            A_R, rhs_R, W = self._empty_rows
        return PlantTerms(
            t, st.H, Minv, st.position, A, rhs, G_w, h, hdot, A_R, rhs_R, W, A_R,
            tau0=tau0, w0=w0, F=None, f0=f0, lam_known=lam_known, depth=depth,
        )  # fmt: skip

    # ------------------------------------------------------------------ solve
    def solve(
        self, P: PlantTerms, tau_free: FloatArray, B: FloatArray | None = None
    ) -> ContactSolution:
        """``qdd``, ``lambda`` and the wrench for ``tau = tau_free + B omega_c`` (exact loop).

        ``B`` (nv, k) is the controller's wrench gain (None: the torque is ``tau_free``).
        See the module docstring for the system solved.

        Raises:
            SimulationError: the constrained dynamics are singular.
        """
        Minv = P.Minv
        u = tau_free - P.H
        if P.tau0 is not None:
            u = u + P.tau0
            if B is not None and P.w0 is not None:
                u = u + B @ P.w0
        a0 = Minv @ u
        r_ = P.A_R.shape[0]
        if not r_:
            w = self._zero_k if P.w0 is None else P.w0
            tau = tau_free if B is None else tau_free + B @ w
            lam = np.zeros(self._m) if P.lam_known is None else P.lam_known
            return ContactSolution(a0, lam, np.asarray(w, dtype=float), tau)
        A, W = P.A_R, P.W
        MA = Minv @ P.Abar.T
        C = Minv @ (B @ W) - MA if B is not None else -MA
        S = A @ C
        r = P.rhs_R - A @ a0
        if r_ == 1:
            s00 = float(S[0, 0])
            if not abs(s00) > 1e-300:
                raise SimulationError(self.singular_message(P, f"A D^-1 A' = {s00!r}"))
            lam_R = r / s00
        else:
            try:
                lam_R = np.linalg.solve(S, r)
            except np.linalg.LinAlgError:
                raise SimulationError(
                    self.singular_message(P, f"A D^-1 A' = {np.round(S, 6).tolist()} is singular")
                ) from None
        qdd: FloatArray = a0 + C @ lam_R
        wrench = W @ lam_R
        if P.w0 is not None:
            wrench = wrench + P.w0
        if P.lam_known is None:
            lam = lam_R
        else:
            lam = P.lam_known.copy()
            lam[self._rigid] = lam_R
        tau = tau_free if B is None else tau_free + B @ wrench
        return ContactSolution(qdd, lam, np.asarray(wrench, dtype=float), tau)

    def singular_message(self, P: PlantTerms, what: str) -> str:
        """The message of a singular constrained dynamics at ``P``."""
        return (
            f"the constrained dynamics are singular at t = {P.t:.6g} s, end-effector at "
            f"{np.round(P.position, 6).tolist()} m: {what} (the constraint gradients are zero "
            "or dependent in joint space at this configuration, e.g. the arm is stretched "
            "along the surface normal or two surface rows are parallel). Start the arm away "
            "from this configuration, or remove the dependent constraint rows."
        )

    # ------------------------------------------------------------------ contact figures
    def summary(self, P: PlantTerms, sol: ContactSolution) -> ContactSummary:
        """In contact, penetration, normal force and friction wrench at ``P`` (logging).

        The pressing force of a surface row is ``-lambda_i g_i`` (``g_i = |dh_i/dp|``).
        """
        if not self._has_uni:
            return ContactSummary(bool(self._m), -math.inf, 0.0, self._zero_k)
        Gl = P.G_w[:, self._lin_cols]
        g = np.sqrt(np.einsum("ij,ij->i", Gl, Gl))
        depth = -P.h / np.maximum(g, 1e-12) if P.depth is None else P.depth
        press = -sol.lam * g
        if not self._all_uni:
            uni = self._unilateral
            press, depth = press[uni], depth[uni]
        top = float(press.max())
        touching = top >= -self._pull_tol if self._all_rigid else top > 0.0
        friction = self._zero_k
        if P.f0 is not None:
            f = P.f0 if P.F is None else P.F @ sol.lam[self._rigid] + P.f0
            friction = -(self._E_w @ f)
        return ContactSummary(
            bool(touching), float(depth.max()), float(np.maximum(press, 0.0).sum()), friction
        )

    def row_contact(self, P: PlantTerms) -> BoolArray | None:
        """Per compliant row, True where its spring presses (None for a rigid contact)."""
        if self._all_rigid or P.lam_known is None:
            return None
        return np.asarray(P.lam_known[self._soft] < 0.0, dtype=bool)

    def check(self, P: PlantTerms, sol: ContactSolution, step_hint: str) -> str | None:
        """The message of a lost rigid contact (a pull, a residual), or None.

        ``step_hint`` names the integration step(s) for the residual's fix.
        """
        R = self._rigid
        if not R.size:
            return None
        if self._all_rigid:  # every row rigid: no row selection (the default plant)
            G_w, lam, h = P.G_w, sol.lam, P.h
        else:
            G_w, lam, h = P.G_w[R], sol.lam[R], P.h[R]
        press = -lam * np.sqrt(np.einsum("ij,ij->i", G_w, G_w))
        pulling = self._rigid_uni & (press < -self._pull_tol)
        t = P.t
        if pulling.any():
            j = int(np.argmax(pulling))
            return (
                f"contact lost at t = {t:.6g} s: constraint row {int(R[j])} would need a pull "
                f"of {-press[j]:.3g} N on the surface (a real contact can only push; "
                f"pull_tolerance = {self._pull_tol:.3g} N). Raise the desired normal force, "
                "slow the motion, ramp the force in, or use a CompliantContact (it lifts off)."
            )
        worst = float(np.abs(h).max())
        if worst > self._res_lim:
            return (
                f"the end-effector left the surface at t = {t:.6g} s: constraint residual "
                f"max|h| = {worst:.3g} > residual_limit = "
                f"{self._res_lim:.3g}. Reduce the step ({step_hint}) or raise the Baumgarte "
                f"rate (baumgarte = {self._a:.3g})."
            )
        return None

    def check_step(self, P: PlantTerms, step: float, fix: Callable[[float], str]) -> None:
        """Raise if RK4 at ``step`` (s) is unstable on the compliant contact's spring at ``P``.

        The spring ``m_eff d'' + c d' + k d = 0`` with ``1 / m_eff = A_i D^-1 A_i' / g_i^2``
        (the arm without its other constraints: the lightest, hence fastest, estimate) has
        the eigenvalues ``lambda``; RK4 is stable when ``|R(h lambda)| <= 1``.

        Raises:
            SimulationOptionError: the step is beyond RK4's stability; the message gives
                the largest stable step and ``fix(largest_stable_step)``.
        """
        S = self._soft
        if not S.size:
            return
        cm = cast(CompliantContact, self._contact)
        A_S = P.A[S]
        g2 = np.einsum("ij,ij->i", P.G_w[S][:, : min(3, self._k)], P.G_w[S][:, : min(3, self._k)])
        inv_m = np.einsum("ij,jk,ik->i", A_S, P.Minv, A_S) / np.where(g2 > 1e-24, g2, 1.0)
        m_eff = 1.0 / float(np.max(inv_m))
        lams = np.roots([m_eff, cm.damping, cm.stiffness])

        def stable(hh: float) -> bool:
            return all(rk4_stable(complex(hh * lam)) for lam in lams)

        if stable(step):
            return
        lo, hi = 0.0, step
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if stable(mid) else (lo, mid)
        wn = math.sqrt(cm.stiffness / m_eff)
        raise SimulationOptionError(
            f"the integration step {step:.3g} s is beyond RK4's stability on the compliant "
            f"contact (stiffness {cm.stiffness:.3g} N/m, damping {cm.damping:.3g} N s/m, "
            f"effective mass {m_eff:.3g} kg: natural frequency sqrt(k/m_eff) = {wn:.3g} rad/s, "
            f"sqrt(k/m_eff) h = {wn * step:.3g}); the largest stable step is {lo:.3g} s. "
            f"{fix(lo)} (or a softer contact)."
        )


class LiftOffCounter:
    """Counts the compliant surface rows that stop pressing (a lift-off), step by step.

    Feed it the terms of every integration step (:meth:`update`); the first call only
    records the rows in contact (an approach from above is not a lift-off).
    """

    __slots__ = ("_prev", "count")

    def __init__(self) -> None:
        self._prev: BoolArray | None = None
        self.count = 0

    @property
    def previous(self) -> BoolArray | None:
        """The rows in contact at the last update (None before the first, or rigid)."""
        return self._prev

    def reset(self) -> None:
        """Forget the previous step and the count."""
        self._prev = None
        self.count = 0

    def update(self, dyn: ContactDynamics, P: PlantTerms) -> str | None:
        """The message of a lift-off at ``P`` (None if none), counting it."""
        return self.update_rows(dyn.row_contact(P), P.t)

    def update_rows(self, rows: BoolArray | None, t: float) -> str | None:
        """:meth:`update` from the rows in contact (:meth:`ContactDynamics.row_contact`) at
        ``t`` (s)."""
        prev, self._prev = self._prev, rows
        if rows is None or prev is None or prev.shape != rows.shape:
            return None
        lost = int(np.count_nonzero(prev & ~rows))
        if not lost:
            return None
        self.count += lost
        return (
            f"the tool lifted off the surface at t = {t:.6g} s (compliant contact, "
            f"{self.count} lift-off(s) so far). Raise the desired normal force or slow the "
            "motion, or pass contact_check='warn' or 'ignore' where lift-off is expected."
        )

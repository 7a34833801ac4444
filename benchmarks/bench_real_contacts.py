"""Real contacts (issue 13): friction, model error, noise, compliance and torque limits.

The case of ``bench_mujoco.py``: Panda and UR5, a circle of radius 0.1 m at 0.2 m/s on a
table, 10 N (ramped in 0.1 s), controller at 1 kHz with the wrench measured at the sample
instant, poles ``[-30, -30, -30]`` and the recommended force preset
``Gains.from_poles(poles, force="robust")`` (``K_F = 0.15``, ``K_FI = 40 1/s``, clamp 50 N),
the measured friction compensation (``friction="measured"``, the default:
``MeasuredFriction()``, the measured friction force with its moment about the contact
point, its constraint-force part low-passed at 10 Hz). On MuJoCo the contact point is the
tool sphere's tip (``FRICTION``); the noise rows print the default (frame origin), ``FRICTION``,
``friction=None`` and the plain ``J_E' Pi_m omega_c`` (``PLAIN``) for comparison.

Tables:

1. **Must show** on the MuJoCo plant (:class:`~motionforce.plants.mujoco.MujocoPlant`): the
   frictionless reference; sliding friction ``mu = 0.1`` and ``0.3``; plant link masses and
   inertias scaled by 1.2 and 0.8 (density scaling: mass and rotational inertia together,
   the controller keeps the nominal model); white wrench noise ``sigma = 0.2 N`` per axis.
   Figures after the ramp (``t >= 0.2 s``): tangential path error RMS (um), normal-force
   error RMS (mN, true contact force, along the normal), contact-loss steps. The paper's
   default gains (``K_F = 0.5``, no integral, no compensation: ``friction=None``) are
   printed next to them.
1b. **Must show on the package's Simulator** (``--tables simulator``): the rows of table 1
   on :class:`~motionforce.Simulator`, sampled at 1 kHz with 4 RK4 substeps, a critically
   damped ``CompliantContact(1e6 N/m, 4000 N s/m)`` and ``Friction(mu)``, with the lift-offs;
   an info row with the damping ratio 0.5 (2000 N s/m), where the -20% arms hop after the
   start's lift-off (docs/contacts.md).
2. **Compliant contact, largest stable K_F**: the predicted value
   (:meth:`MotionForceController.check_sampled_stability`, ZOH analysis of
   :mod:`motionforce.force_loop` with ``m_eff`` at the start) next to the one measured by
   bisection on a sampled simulation of the arm (Pinocchio ``aba``, RK4 at ``T / 20``)
   pressing a Kelvin-Voigt contact ``F = k x + c x'`` (unilateral) with damping ratio 0.5 on
   ``m_eff``, for ``k`` from 1e4 to 1e7 N/m. A run (0.5 N force step) is unstable when the
   tool lifts off or its force error grows (the last 50 periods' peak above the 50 before).
3. **Saturation**: a 0.4 rad step of every joint's reference with fast poles
   (``[-60, -60, -60]``) under the URDF's effort and velocity limits
   (``torque_limits="urdf"``, ``velocity_limits="urdf"``) on the Simulator and on MuJoCo
   (solimp dmin 0.5, see ``SAT_SOLIMP``): the largest normal-force overshoot over 10 N, the
   smallest motion scale ``s``, the saturated and governed steps, the lift-off steps, the
   largest joint speed over its limit and the tool's largest velocity-product normal
   acceleration ``c``; with effort limits only and MuJoCo's default contact for the record.

Run::

    python benchmarks/bench_real_contacts.py            # all tables, 2 s runs
    python benchmarks/bench_real_contacts.py --quick    # 1 s runs, Panda only
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_mujoco import PERIOD, CircleCase, circle_case, figures

from motionforce import (
    ConstraintForce,
    FixedJoint,
    Gains,
    MotionForceController,
    Robot,
)
from motionforce.constraints import Plane
from motionforce.friction import MeasuredFriction

#: motion poles: -30 (bench_mujoco uses -20): the plant's 20% mass error is a torque
#: disturbance the motion PID rejects as ``1 / K_I``; at -20 it leaves ~70 um on the Panda
POLES = [-30.0] * 3
#: MuJoCo's friction rows: time constant 0.5 s (not bench_mujoco's 0.1 s): MuJoCo's convex
#: friction lifts a sliding contact when ``mu b_f v m_eff / F_n`` exceeds ~0.15
#: (/work/shared/notes/mujoco-contact.md); at mu = 0.3 that needs ``b_f ~ 4 1/s``. The
#: measured tangential force is ``mu F_n`` to 0.1% with it.
SOLREFFRICTION = (0.5, 1.0)
#: the MuJoCo tool sphere's radius, m
TOOL_RADIUS = 0.015
#: the MuJoCo tool's compensation: the default with the contact point at the sphere's tip
#: (the tool frame's z axis points into the surface, the sphere is centred on its origin)
FRICTION = MeasuredFriction(contact_point=(0.0, 0.0, TOOL_RADIUS))
#: the plain compensation J_E' Pi_m omega_c (all five motion-subspace axes, unfiltered)
PLAIN = MeasuredFriction("all", force_cutoff=None)
#: must-show bounds: (tangential m, normal-force N) per case kind
BOUNDS = {"friction": (25e-6, 20e-3), "mass": (50e-6, 100e-3), "noise": (math.inf, 60e-3)}


def controller(case: CircleCase, gains: Gains, **options: Any) -> MotionForceController:
    return MotionForceController(
        case.robot,
        case.plane,
        case.reference,
        case.force,
        gains,
        control_period=PERIOD,
        **options,
    )


@dataclass(frozen=True)
class Row:
    robot: str
    case: str
    kind: str
    tangential: float
    force: float
    losses: int


def run_mujoco(
    case: CircleCase,
    t_final: float,
    gains: Gains,
    *,
    mu: float = 0.0,
    mass_scale: float = 1.0,
    noise: float = 0.0,
    **options: Any,
) -> tuple[float, float, int]:
    from motionforce.plants import ContactSettings, ToolSphere
    from motionforce.plants.mujoco import MujocoPlant

    if mu > 0.0:
        contact = ContactSettings(
            friction=mu, solimp=(0.9, 0.95, 0.001, 0.5, 2.0), solreffriction=SOLREFFRICTION
        )
    else:
        contact = ContactSettings()
    plant_robot = case.robot if mass_scale == 1.0 else case.robot.with_scaled_inertias(mass_scale)
    plant = MujocoPlant(
        plant_robot, case.plane, ToolSphere(TOOL_RADIUS), contact=contact, wrench_noise=noise
    )
    q0, v0 = case.start()
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # contact losses are counted in the table
        log = plant.run(
            controller(case, gains, **options),
            case.reference.t0 + t_final,
            control_period=PERIOD,
            q0=q0,
            v0=v0,
            t0=case.reference.t0,
        )
    f = figures(case, log, time.perf_counter() - start)
    return f.tangential_rms, f.force_rms, f.losses


#: the package's Simulator: a Kelvin-Voigt contact, 1e6 N/m, critically damped on the ~4 kg
#: of the arms along the normal (``2 sqrt(k m_eff)``; damping ratio 1.0-1.1 on the Panda's
#: 3.2-4.0 kg and the UR5's 2.7-3.4 kg), the damping ratio of MuJoCo's ``solref`` (dampratio
#: 1) on the other plant. With the damping ratio 0.5 (2000 N s/m) the -20% rows hop after
#: the start's lift-off (the "zeta 0.5" info rows): see the README and docs/contacts.md.
SIM_STIFFNESS, SIM_DAMPING = 1e6, 4000.0
#: the underdamped contact of the info rows (damping ratio ~0.5)
SIM_DAMPING_LOW = 2000.0


def run_simulator(
    case: CircleCase,
    t_final: float,
    gains: Gains,
    *,
    mu: float = 0.0,
    mass_scale: float = 1.0,
    damping: float = SIM_DAMPING,
    noise: float = 0.0,
    **options: Any,
) -> tuple[float, float, int]:
    """The case on the package's Simulator, sampled at 1 kHz (4 RK4 substeps), compliant
    contact (``SIM_STIFFNESS``, ``damping``) and regularised Coulomb friction
    (``contact_models``); returns the figures and the lift-offs (contact losses)."""
    from motionforce import Simulator
    from motionforce.contact_models import CompliantContact, Friction

    plant = case.robot if mass_scale == 1.0 else case.robot.with_scaled_inertias(mass_scale)
    sim = Simulator(
        controller(case, gains, **options),
        plant=plant,
        mode="sampled",
        control_period=PERIOD,
        substeps=4,
        contact=CompliantContact(SIM_STIFFNESS, damping),
        friction=Friction(mu) if mu > 0 else None,
        contact_check="ignore",
        wrench_noise=noise if noise > 0 else None,
        noise_seed=0,
    )
    q0, v0 = case.start()
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = sim.run(q0, v0, case.reference.t0 + t_final, t0=case.reference.t0)
    f = figures(case, log, time.perf_counter() - start)
    return f.tangential_rms, f.force_rms, int(log.lift_offs)


SIM_ROWS = (
    ("frictionless", "reference", {}),
    ("mu = 0.1", "friction", {"mu": 0.1}),
    ("mu = 0.3", "friction", {"mu": 0.3}),
    ("masses x1.2", "mass", {"mass_scale": 1.2}),
    ("masses x0.8", "mass", {"mass_scale": 0.8}),
    ("masses x0.8, zeta 0.5 (2000 N s/m)", "info",
     {"mass_scale": 0.8, "damping": SIM_DAMPING_LOW}),
    ("noise 0.2 N", "noise", {"noise": 0.2}),
    ("noise 0.2 N, mu = 0.1", "noise", {"noise": 0.2, "mu": 0.1}),
)  # fmt: skip


def simulator_table(names: list[str], t_final: float) -> bool:
    print(
        f"\n### 1b. Must show on the package's Simulator (compliant {SIM_STIFFNESS:.0e} N/m, "
        f"{SIM_DAMPING:g} N s/m, Coulomb friction)"
        "\n\n| robot | case | tangential RMS (um) | normal-force RMS (mN) | lift-offs "
        "| paper gains: um | paper gains: mN |\n|---|---|---|---|---|---|---|"
    )
    robust = Gains.from_poles(POLES, force="robust")
    paper = Gains.from_poles(POLES, kf=0.5)
    ok = True
    for name in names:
        case = circle_case(name)
        t = min(t_final, case.duration)
        for label, kind, kw in SIM_ROWS:
            tan, fr, lifts = run_simulator(case, t, robust, **kw)  # type: ignore[arg-type]
            btan, bfr, _ = run_simulator(case, t, paper, friction=None, **kw)  # type: ignore[arg-type]
            bound = BOUNDS.get(kind)
            met = bound is None or (tan <= bound[0] and fr <= bound[1])
            ok &= met
            print(
                f"| {name} | {label} | {tan * 1e6:.3g} | {fr * 1e3:.3g} | {lifts} "
                f"| {btan * 1e6:.3g} | {bfr * 1e3:.3g} |" + ("" if met else " NOT met")
            )
    return ok


#: (label, kind, plant options, friction): MuJoCo reports mu = 0.3 (the bound is the
#: Simulator's, issue 13), so its row is "info"
MUST_SHOW: tuple[tuple[str, str, dict[str, Any], Any], ...] = (
    ("frictionless", "reference", {}, FRICTION),
    ("mu = 0.1", "friction", {"mu": 0.1}, FRICTION),
    ("mu = 0.1, contact point at the origin", "friction", {"mu": 0.1}, "measured"),
    ("mu = 0.3", "info", {"mu": 0.3}, FRICTION),
    ("masses x1.2", "mass", {"mass_scale": 1.2}, FRICTION),
    ("masses x0.8", "mass", {"mass_scale": 0.8}, FRICTION),
    ("noise 0.2 N", "noise", {"noise": 0.2}, FRICTION),
    ("noise 0.2 N, contact point at the origin", "noise", {"noise": 0.2}, "measured"),
    ("noise 0.2 N, friction=None", "info", {"noise": 0.2}, None),
    ("noise 0.2 N, plain J_E' Pi_m omega_c", "info", {"noise": 0.2}, PLAIN),
)


def must_show(names: list[str], t_final: float, baseline: bool) -> bool:
    print(
        "\n### 1. Must show on MuJoCo (preset force='robust')\n\n"
        "| robot | case | tangential RMS (um) | normal-force RMS (mN) | contact-loss steps "
        "| paper gains: um | paper gains: mN |\n|---|---|---|---|---|---|---|"
    )
    robust = Gains.from_poles(POLES, force="robust")
    paper = Gains.from_poles(POLES, kf=0.5)
    ok = True
    for name in names:
        case = circle_case(name)
        t = min(t_final, case.duration)
        for label, kind, kw, friction in MUST_SHOW:
            tan, fr, loss = run_mujoco(case, t, robust, friction=friction, **kw)
            if baseline:
                btan, bfr, _ = run_mujoco(case, t, paper, friction=None, **kw)
                base = f"{btan * 1e6:.3g} | {bfr * 1e3:.3g}"
            else:
                base = "- | -"
            bound = BOUNDS.get(kind)
            met = bound is None or (tan <= bound[0] and fr <= bound[1])
            ok &= met
            print(
                f"| {name} | {label} | {tan * 1e6:.3g} | {fr * 1e3:.3g} | {loss} | {base} |"
                + ("" if met else " NOT met")
            )
    return ok


# ---------------------------------------------------------------- compliant-contact sweep
class CompliantArm:
    """The arm on a Kelvin-Voigt plane, sampled control (ZOH), RK4 at ``T / substeps``.

    Contact force ON the surface ``-(k x + c x') n`` for penetration ``x = -n'(p - p0) > 0``
    (0 otherwise: unilateral), applied to the end-effector as the external wrench.
    """

    def __init__(self, robot: Robot, plane: Plane, k: float, c: float, substeps: int = 20):
        self.robot, self.k, self.c, self.sub = robot, k, c, substeps
        self.model = robot.model
        self.data = self.model.createData()
        self.fid = robot.ee_frame_id
        self.n = np.asarray(plane.normal, dtype=float)
        self.p0 = np.asarray(plane.point, dtype=float)

    def contact(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """``(J6, force ON the surface (3,), penetration)``."""
        m, d, fid = self.model, self.data, self.fid
        pin.forwardKinematics(m, d, q, v)
        pin.updateFramePlacements(m, d)
        J6 = pin.computeFrameJacobian(m, d, q, fid, pin.LOCAL_WORLD_ALIGNED)
        p = d.oMf[fid].translation
        x = -float(self.n @ (p - self.p0))
        xd = -float(self.n @ (J6[:3] @ v))
        mag = self.k * x + self.c * xd if x > 0 else 0.0
        return J6, -max(mag, 0.0) * self.n, x

    def accel(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        J6, f, _ = self.contact(q, v)
        return pin.aba(self.model, self.data, q, v, tau - J6[:3].T @ f)

    def run(self, ctrl: MotionForceController, q: np.ndarray, periods: int) -> np.ndarray:
        """The normal-force error at each sample (N)."""
        m, T = self.model, PERIOD
        h = T / self.sub
        v = np.zeros(self.model.nv)
        t = 0.0
        errors = np.zeros(periods)
        for i in range(periods):
            _, f, _ = self.contact(q, v)
            w = np.concatenate([f, np.zeros(3)])
            errors[i] = 10.0 + float(self.n @ f)
            tau = ctrl.compute(t, q, v, w)
            for _ in range(self.sub):
                a1 = self.accel(q, v, tau)
                q2, v2 = pin.integrate(m, q, 0.5 * h * v), v + 0.5 * h * a1
                a2 = self.accel(q2, v2, tau)
                q3, v3 = pin.integrate(m, q, 0.5 * h * v2), v + 0.5 * h * a2
                a3 = self.accel(q3, v3, tau)
                q4, v4 = pin.integrate(m, q, h * v3), v + h * a3
                a4 = self.accel(q4, v4, tau)
                q = pin.integrate(m, q, h / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
                v = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
                t += h
            if not np.all(np.isfinite(v)) or abs(errors[i]) > 1e3:
                errors[i:] = np.inf
                break
        return errors


def _press_case(name: str) -> tuple[Robot, Plane, np.ndarray]:
    case = circle_case(name)
    q0, _ = case.start()
    return case.robot, case.plane, q0


def measured_max_kf(
    robot: Robot, plane: Plane, q0: np.ndarray, k: float, c: float, guess: float, periods: int
) -> float:
    """Bisection on "the force error grows" in the simulated arm, bracket around ``guess``."""
    kfi = 0.0

    def unstable(kf: float) -> bool:
        ctrl = MotionForceController(
            robot,
            plane,
            FixedJoint(q0),
            ConstraintForce(10.0),
            Gains.from_poles(POLES, kf=kf, kfi=kfi),
        )
        arm = CompliantArm(robot, plane, k, c)
        # start pressing 9.5 N (penetration 9.5 N / k): a 0.5 N force step
        qs = np.array(q0, dtype=float)
        err = arm.run(ctrl, _pressed(robot, plane, qs, 9.5 / k), periods)
        if np.any(err >= 10.0 - 1e-9):  # lift-off: the force error reached the whole 10 N
            return True
        # the dominant mode's growth: the last 50 periods' peak against the 50 before
        before, last = np.max(np.abs(err[-100:-50])), np.max(np.abs(err[-50:]))
        if last < 1e-6:  # decayed to the integration's round-off floor (~1e-9 N): stable
            return False
        return not (last < before)

    lo, hi = 0.5 * guess, 1.5 * guess
    if not unstable(hi):
        return math.inf
    if unstable(lo):
        return 0.0
    while hi - lo > 0.01 * guess:
        mid = 0.5 * (lo + hi)
        if unstable(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _pressed(robot: Robot, plane: Plane, q: np.ndarray, depth: float) -> np.ndarray:
    """``q`` moved so that the end-effector is ``depth`` below the plane (Newton on J)."""
    model, data = robot.model, robot.model.createData()
    n, p0 = np.asarray(plane.normal, float), np.asarray(plane.point, float)
    for _ in range(5):
        pin.framesForwardKinematics(model, data, q)
        x = -float(n @ (data.oMf[robot.ee_frame_id].translation - p0))
        J = pin.computeFrameJacobian(model, data, q, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
        a = -n @ J[:3]
        q = pin.integrate(model, q, a * (depth - x) / float(a @ a))
    return q


def stiffness_sweep(names: list[str], periods: int) -> bool:
    print(
        "\n### 2. Compliant contact: largest stable K_F, predicted vs measured (bisection)\n\n"
        "| robot | k (N/m) | m_eff (kg) | c (N s/m) | k T^2 / m_eff | predicted | measured "
        "| error |\n|---|---|---|---|---|---|---|---|"
    )
    ok = True
    for name in names:
        robot, plane, q0 = _press_case(name)
        probe = MotionForceController(
            robot, plane, FixedJoint(q0), ConstraintForce(10.0), Gains.from_poles(POLES)
        )
        for k in (1e4, 1e5, 1e6, 1e7):
            with warnings.catch_warnings():  # K_F = 0 on an undamped contact: marginal
                warnings.simplefilter("ignore")
                probe_rec = probe.check_sampled_stability(PERIOD, stiffness=k, q=q0)
            m_eff = probe_rec.effective_mass
            assert m_eff is not None
            c = 2.0 * 0.5 * math.sqrt(k * m_eff)
            rec = probe.check_sampled_stability(PERIOD, stiffness=k, damping=c, q=q0)
            pred = rec.max_stable_kf
            meas = measured_max_kf(robot, plane, q0, k, c, pred, periods)
            err = abs(meas - pred) / pred
            ok &= err <= 0.10
            print(
                f"| {name} | {k:.0e} | {m_eff:.3g} | {c:.3g} | {rec.stiffness_number:.3g} "
                f"| {pred:.3g} | {meas:.3g} | {100 * err:.1f}% |"
            )
    return ok


# ---------------------------------------------------------------- saturation step
#: MuJoCo's contact for the saturation rows: solimp dmin 0.5 (not the default 0.99). MuJoCo
#: constrains ``J qacc``, not ``J qacc + Jdot v``: a sliding tool's velocity-product normal
#: acceleration ``c`` moves its soft contact's rest point by ``c / k`` and lifts the tool once
#: ``c > (1 - d) / d F / m_eff`` (motionforce.saturation; 0.03 m/s^2 at d = 0.99). At
#: d = 0.5 the threshold is ``F / m_eff`` ~ 2.7 m/s^2 and the contact stiffness at 10 N is
#: ~1e6 N/m, that of table 1b's compliant Simulator.
SAT_SOLIMP = (0.5, 0.95, 0.001, 0.5, 2.0)
#: the stiffness of MuJoCo's default contact at 10 N (0.28 um): the Simulator's check row
SAT_STIFFNESS = 3e7


def _normal_drift(robot: Robot, plane: Plane, log: Any) -> np.ndarray:
    """``c = n' Jdot v`` (m/s^2) at each logged state: the tool's normal acceleration at
    ``qdd = 0`` (Pinocchio's classical acceleration), > 0 away from the surface."""
    model, data, n = robot.model, robot.model.createData(), np.asarray(plane.normal, float)
    out = np.zeros(len(log.t))
    a0 = np.zeros(model.nv)
    for i, (q, v) in enumerate(zip(log.q, log.v, strict=True)):
        pin.forwardKinematics(model, data, q, v, a0)
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(
            model, data, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        out[i] = float(n @ acc.linear)
    return out


def saturation_step(names: list[str]) -> bool:
    """A 0.4 rad step of every joint, poles [-60]*3, the force preset, 10 N (ramp 50 ms).

    The must-show rows (``limits = effort+velocity``): ``torque_limits="urdf"`` and
    ``velocity_limits="urdf"`` (the velocity governor of motionforce.saturation) on the
    Simulator (rigid, 1 kHz) and on MuJoCo (``SAT_SOLIMP``). The other rows are the record:
    effort limits only (the joints reach 2.4 times their velocity limits), MuJoCo's default
    contact (the hop), and a Kelvin-Voigt Simulator contact at MuJoCo's stiffness (a contact
    that includes ``Jdot v``: no lift-off at the same speeds).
    """
    print(
        "\n### 3. Saturation: 0.4 rad step, poles [-60]*3, URDF limits\n\n"
        "| robot | plant | limits | force overshoot (%) | min s | saturated steps "
        "| governed steps | lift-off steps | max v / V | max c (m/s^2) | final error (rad) |"
        "\n|---|---|---|---|---|---|---|---|---|---|---|"
    )
    from motionforce import ConstraintManifold, Simulator
    from motionforce.contact_models import CompliantContact
    from motionforce.plants import ContactSettings, ToolSphere
    from motionforce.plants.mujoco import MujocoPlant

    rows = (  # (plant, contact, velocity limits, must-show)
        ("Simulator (rigid)", None, "urdf", True),
        ("MuJoCo (dmin 0.5)", SAT_SOLIMP, "urdf", True),
        ("Simulator (rigid)", None, None, False),
        ("Simulator (Kelvin-Voigt 3e7 N/m)", None, None, False),
        ("MuJoCo (default)", None, None, False),
        ("MuJoCo (dmin 0.5)", SAT_SOLIMP, None, False),
    )
    ok = True
    for name in names:
        robot, plane, q_start = _press_case(name)
        man = ConstraintManifold(robot, plane)
        q0 = man.project(q_start, 0.0)[0]
        target = man.project(q0 + 0.4, 0.0)[0]
        n = np.asarray(plane.normal, dtype=float)
        vmax = np.array(robot.model.velocityLimit, dtype=float)
        for plant_name, solimp, vlim, must in rows:
            ctrl = MotionForceController(
                robot,
                plane,
                FixedJoint(target),
                ConstraintForce(10.0, ramp_time=0.05),
                Gains.from_poles([-60.0] * 3, force="robust"),
                torque_limits="urdf",
                velocity_limits=vlim,
                control_period=PERIOD,
            )
            scales: list[float] = []
            sigmas: list[float] = []

            def logged(
                *args: Any, _c: Any = ctrl.compute, _o: Any = ctrl, _s: Any = scales,
                _g: Any = sigmas,
            ) -> np.ndarray:  # fmt: skip
                tau = _c(*args)
                _s.append(_o.last_output.saturation)
                _g.append(_o.last_output.velocity_scale)
                return tau

            ctrl.compute = logged  # type: ignore[method-assign,assignment]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if plant_name.startswith("MuJoCo"):
                    contact = (
                        ContactSettings() if solimp is None else ContactSettings(solimp=solimp)
                    )
                    plant = MujocoPlant(robot, plane, ToolSphere(0.015), contact=contact)
                    log: Any = plant.run(
                        ctrl, 1.0, control_period=PERIOD, q0=q0, v0=np.zeros(robot.nv)
                    )
                    losses = int(log.contact_loss_steps)
                elif "Kelvin" in plant_name:
                    m_eff = 3.5  # ~ both arms' normal effective mass here
                    kv = CompliantContact(SAT_STIFFNESS, 2 * 0.7 * math.sqrt(SAT_STIFFNESS * m_eff))
                    sim = Simulator(
                        ctrl, mode="sampled", control_period=PERIOD, substeps=8, contact=kv,
                        contact_check="ignore",
                    )  # fmt: skip
                    log = sim.run(q0, np.zeros(robot.nv), 1.0)
                    losses = int(log.lift_offs)
                else:
                    sim = Simulator(ctrl, mode="sampled", control_period=PERIOD, substeps=2)
                    log = sim.run(q0, np.zeros(robot.nv), 1.0)
                    losses = 0
            f = -(log.wrench[:, :3] @ n)
            w = log.t >= 0.05
            overshoot = max(0.0, float(np.max(f[w])) / 10.0 - 1.0)
            sat = int(np.count_nonzero(np.any(log.saturated, axis=1)))
            governed = int(np.count_nonzero(np.array(sigmas) < 1.0))
            e = float(np.max(np.abs(log.e[-1])))
            c = float(np.max(_normal_drift(robot, plane, log)))
            vv = float(np.max(np.abs(log.v) / vmax))
            met = overshoot <= 0.5 and e < 0.05
            if must:
                ok &= met
            limits = "effort+velocity" if vlim else "effort"
            flag = ("" if met else " NOT met") if must else " (record)"
            print(
                f"| {name} | {plant_name} | {limits} | {100 * overshoot:.1f} | {min(scales):.3f} "
                f"| {sat} | {governed} | {losses} | {vv:.2f} | {c:.2f} | {e:.2g} |{flag}"
            )
    return ok


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="1 s runs, the Panda only")
    parser.add_argument("--robots", nargs="+", default=["panda", "ur5"])
    parser.add_argument("--t-final", type=float, default=2.0, help="simulated s per run")
    parser.add_argument("--no-baseline", action="store_true", help="skip the paper-gain runs")
    parser.add_argument(
        "--tables",
        nargs="+",
        default=["must", "simulator", "sweep", "saturation"],
        help="which tables",
    )
    args = parser.parse_args(argv)
    names = ["panda"] if args.quick else args.robots
    t_final = 1.0 if args.quick else args.t_final
    ok = True
    if "must" in args.tables:
        ok &= must_show(names, t_final, not args.no_baseline)
    if "simulator" in args.tables:
        ok &= simulator_table(names, t_final)
    if "sweep" in args.tables:
        ok &= stiffness_sweep(names, 300 if args.quick else 400)
    if "saturation" in args.tables:
        ok &= saturation_step(names)
    print(f"\nmust-show (issue 13): {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

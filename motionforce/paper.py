"""The paper's illustration example (Section 5): a 2-link planar arm on a circle.

One code path for ``motionforce paper`` and ``examples/paper_planar_arm.py``:
:class:`PaperConfig` holds every parameter, :func:`run_paper` simulates and measures,
:func:`write_outputs` writes ``trajectory.csv``, ``metrics.json`` and the plots, and
:func:`run_and_report` does both and prints the summary table.

The task (Section 5, with the corrections of ``ERRATA.md``). Craig's arm (two links of
length ``l``, point masses ``m1``, ``m2`` at the distal ends, gravity ``g`` along ``-y``)
keeps its tip ``P`` inside the circle ``x^2 + y^2 = l^2`` (:class:`~.constraints.Circle`,
``side="inside"``: ``h = l^2 - x^2 - y^2`` in m^2, positive in free space), moves so that
``y_PD(t) = 0.5 l sin t`` and presses outward with the radial wrench (ON the surface,
:mod:`motionforce.conventions`)::

    omega_cD(x, y) = alpha (l^2 + y^2) / l^3 [x, y]'         (N; magnitude alpha (1 + y^2/l^2))

evaluated at the ACTUAL tip position. On the branch ``q2 = -2 pi / 3`` (eqn 5.5), so
``J_g = [1 0]'`` and ``Jdot_g = 0``, the joint reference is (eqns 5.6-5.8, ERRATA 5.7-5.8)::

    q1D    = pi/3 + asin(y_PD / l)
    q1D_d  = y_PD_d / (l cos(q1D - pi/3))
    q1D_dd = {y_PD_dd / l + sin(q1D - pi/3) q1D_d^2} / cos(q1D - pi/3)

(for the other branch ``q2 = +2 pi / 3`` replace ``pi/3`` by ``-pi/3``). The controller is
eqn 4.24 with gains from a triple pole at -5 (``K_D = 15``, ``K_P = 75``, ``K_I = 125``) and
``K_F = 0.5``; the arm starts on the circle with ``e(0) = q1D(0) - q1(0) = -0.1`` rad and
``e'(0) = 0``. With an exact model the error must follow the LTI law
``e'' + K_D e' + K_P e + K_I int e = 0`` (eqn 4.20) and the force error must vanish.

Studies run next to the main simulation (each varies only the parameters it names):

* decoupling: ``alpha`` and ``K_F`` changed (default to 10 and 2); ``e(t)`` must not change;
* mismatch: the controller's ``m2`` scaled (default 1.2, the plant exact) for several
  ``K_F``; motion is independent of ``K_F`` and the force error scales exactly as
  ``1 / (1 + K_F)`` (the ``J'``-projection of the plant equation does not contain the force
  terms, and its force-subspace part gives ``(1 + K_F)(omega_c - omega_cD) = J_E'^-1 r(t)``
  with ``r`` the model-error torque, independent of ``K_F``);
* moving surface: the circle's centre moves as ``(0.1 sin 2t, 0)`` (Remark 4.2); with the
  terms of eqn 16' the error follows the LTI law, without them it does not. On a moving
  circle ``omega_cD`` is the same formula in coordinates relative to the centre (radial), and
  the same joint reference ``q1D(t)`` is tracked (``q2`` follows the surface).

In sampled mode (Remark 4.3, ERRATA) ``K_F >= 1`` diverges; a study run that loses contact
is recorded with its error message instead of stopping the others.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np
import pinocchio as pin

from ._validation import FloatArray
from .constraints.base import Constraint
from .constraints.circle import Circle
from .constraints.motion import Oscillation
from .constraints.moving import Moving
from .controller import MotionForceController
from .errors import MotionForceError, PaperConfigError, RobotModelError
from .gains import Gains
from .lti import LTIErrorSolution, lti_error_solution
from .references import JointFunction, WrenchFunction
from .robot import Robot
from .simulation import SimulationLog, Simulator
from .urdf_tools import planar_arm_urdf

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "PACKAGED_URDF",
    "PaperConfig",
    "PaperResult",
    "add_arguments",
    "arm_poses",
    "build_robots",
    "circle_points",
    "compute_metrics",
    "config_from_args",
    "decoupling_study",
    "desired_wrench",
    "figures",
    "format_summary",
    "initial_state",
    "joint_reference",
    "lti_solution",
    "make_constraint",
    "mismatch_study",
    "moving_surface_study",
    "run_and_report",
    "run_paper",
    "simulate",
    "surface_centre",
    "write_outputs",
]

#: The paper's arm shipped with the package (``l = 1`` m, ``m1 = m2 = 1`` kg).
PACKAGED_URDF = Path(__file__).parent / "data" / "planar_2dof.urdf"

#: Files written by :func:`write_outputs` (the PNGs only when plots are on).
CSV_NAME = "trajectory.csv"
METRICS_NAME = "metrics.json"
REPLAY_NAME = "replay.html"
PLOT_NAMES = ("error_vs_lti.png", "forces.png", "residual.png", "path.png")

_MODES = ("continuous", "sampled")


@dataclass(frozen=True)
class PaperConfig:
    """Every parameter of the Section 5 reproduction (defaults: the paper's values).

    Arm and task:
        urdf: the plant's URDF, a path or the URDF text (default: the packaged arm). If its
            link lengths or masses differ from ``length``, ``m1``, ``m2`` the packaged file
            is replaced by ``planar_arm_urdf(2, lengths=length, masses=[m1, m2])``; a user
            URDF must match them.
        ee_frame: the tip frame.
        length: ``l``, link length and circle radius (m).
        m1, m2: point masses at the distal link ends (kg).
        gravity: ``g`` (m/s^2), along ``-y``.
        alpha: force scale (N): ``omega_cD = alpha (l^2 + y^2) / l^3 [x, y]``.
        y_amplitude, y_frequency: ``y_PD(t) = y_amplitude l sin(y_frequency t)`` (-, rad/s).
        branch: ``-1`` for ``q2 = -2 pi/3`` (the paper's), ``+1`` for ``+2 pi/3``.

    Controller:
        poles: closed-loop error poles (1/s), 3 (PID) or 2 (PD) negative reals.
        kf: force feedback gain ``K_F`` (-).
        surface_motion_terms: keep eqn 16' (False drops the moving-surface terms).
        controller_m2_scale: the controller's model uses ``m2 * controller_m2_scale``.

    Initial state:
        e0, ed0: ``e(0) = q1D(0) - q1(0)`` (rad) and ``e'(0)`` (rad/s).

    Simulation:
        t_final: s. dt: RK4 step (s, continuous mode). mode: ``"continuous"`` or
        ``"sampled"``. control_period: s (sampled mode). substeps: plant RK4 steps per
        period (sampled mode). baumgarte: constraint stabilisation rate (1/s).
        progress: show progress bars.

    Surface:
        moving: the circle's centre moves as ``(moving_amplitude sin(moving_frequency t),
        0)`` (m, rad/s) in the main run.

    Studies:
        decoupling, decoupling_alpha, decoupling_kf: rerun with these ``alpha``, ``K_F``.
        mismatch, mismatch_kf, mismatch_m2_scale: the model-error study.
        moving_study: run the moving surface with and without the 16' terms.
        steady_start: start (s) of the window of the "steady" force error; clipped to
            ``t_final / 2`` for short runs.
        jobs: processes for the studies' simulations (0: one per CPU core, 1: in this
            process). The main run always runs alone first, so its wall time is honest.
    """

    urdf: str = str(PACKAGED_URDF)
    ee_frame: str = "ee"
    length: float = 1.0
    m1: float = 1.0
    m2: float = 1.0
    gravity: float = 9.81
    alpha: float = 5.0
    y_amplitude: float = 0.5
    y_frequency: float = 1.0
    branch: int = -1
    poles: tuple[float, ...] = (-5.0, -5.0, -5.0)
    kf: float = 0.5
    surface_motion_terms: bool = True
    controller_m2_scale: float = 1.0
    e0: float = -0.1
    ed0: float = 0.0
    t_final: float = 10.0
    dt: float = 1e-3
    mode: str = "continuous"
    control_period: float = 1e-3
    substeps: int = 4
    baumgarte: float = 20.0
    progress: bool = False
    moving: bool = False
    moving_amplitude: float = 0.1
    moving_frequency: float = 2.0
    decoupling: bool = True
    decoupling_alpha: float = 10.0
    decoupling_kf: float = 2.0
    mismatch: bool = True
    mismatch_kf: tuple[float, ...] = (0.0, 0.5, 2.0)
    mismatch_m2_scale: float = 1.2
    moving_study: bool = True
    steady_start: float = 5.0
    jobs: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "poles", tuple(float(p) for p in self.poles))
        object.__setattr__(self, "mismatch_kf", tuple(float(k) for k in self.mismatch_kf))
        positive = {
            "length": self.length,
            "m1": self.m1,
            "m2": self.m2,
            "t_final": self.t_final,
            "dt": self.dt,
            "control_period": self.control_period,
            "controller_m2_scale": self.controller_m2_scale,
            "mismatch_m2_scale": self.mismatch_m2_scale,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0):
                raise PaperConfigError(f"{name} must be a positive number, got {value!r}.")
        for name, value in (
            ("gravity", self.gravity),
            ("alpha", self.alpha),
            ("y_frequency", self.y_frequency),
            ("e0", self.e0),
            ("ed0", self.ed0),
            ("moving_amplitude", self.moving_amplitude),
            ("moving_frequency", self.moving_frequency),
            ("decoupling_alpha", self.decoupling_alpha),
            ("steady_start", self.steady_start),
        ):
            if not math.isfinite(value):
                raise PaperConfigError(f"{name} must be finite, got {value!r}.")
        for name, value in (("kf", self.kf), ("decoupling_kf", self.decoupling_kf)):
            if not (math.isfinite(value) and value >= 0):
                raise PaperConfigError(f"{name} must be >= 0, got {value!r}.")
        if any(not (math.isfinite(k) and k >= 0) for k in self.mismatch_kf):
            raise PaperConfigError(f"mismatch_kf must be >= 0, got {list(self.mismatch_kf)}.")
        if not 0.0 <= abs(self.y_amplitude) < 1.0:
            raise PaperConfigError(
                f"|y_amplitude| must be < 1 (y_PD = y_amplitude l sin t stays on the circle, "
                f"asin defined), got {self.y_amplitude!r}."
            )
        if self.branch not in (-1, 1):
            raise PaperConfigError(f"branch must be -1 or +1, got {self.branch!r}.")
        if not (isinstance(self.jobs, int) and self.jobs >= 0):
            raise PaperConfigError(
                f"jobs must be an integer >= 0 (0: one process per core), got {self.jobs!r}."
            )
        if len(self.poles) not in (2, 3) or any(not p < 0 for p in self.poles):
            raise PaperConfigError(
                f"poles must be 2 or 3 negative reals (1/s), got {list(self.poles)}."
            )
        if self.mode not in _MODES:
            raise PaperConfigError(f"mode must be one of {_MODES}, got {self.mode!r}.")
        if not isinstance(self.substeps, int) or self.substeps < 1:
            raise PaperConfigError(f"substeps must be a positive integer, got {self.substeps!r}.")
        if not (math.isfinite(self.baumgarte) and self.baumgarte >= 0):
            raise PaperConfigError(f"baumgarte must be >= 0 (1/s), got {self.baumgarte!r}.")

    @property
    def gains(self) -> Gains:
        """:meth:`Gains.from_poles` of ``poles`` with ``kf``."""
        return Gains.from_poles(list(self.poles), kf=self.kf)

    @property
    def q2_branch(self) -> float:
        """``q2D = branch 2 pi / 3`` (rad), eqn 5.5."""
        return self.branch * 2.0 * math.pi / 3.0

    @property
    def steady_window_start(self) -> float:
        """``min(steady_start, t_final / 2)`` (s)."""
        return min(self.steady_start, 0.5 * self.t_final)

    def replace(self, **changes: Any) -> PaperConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every field (tuples as lists)."""
        out = dataclasses.asdict(self)
        for key, value in out.items():
            if isinstance(value, tuple):
                out[key] = list(value)
        return out


@dataclass
class PaperResult:
    """What :func:`run_paper` returns.

    Attributes:
        config: the configuration run.
        log: the main simulation.
        lti: the LTI error solution (eqn 4.20) from the log's initial state, on ``log.t``.
        metrics: the metrics written to ``metrics.json`` (see :func:`run_paper`).
    """

    config: PaperConfig
    log: SimulationLog
    lti: LTIErrorSolution
    metrics: dict[str, Any] = field(default_factory=dict)


# ---------------------------------------------------------------------- the example's pieces
def _planar_parameters(robot: Robot) -> tuple[float, float, float, float]:
    """``(l1, l2, m1, m2)`` of a 2-link planar arm model (m, kg)."""
    model = robot.model
    if model.njoints != 3:
        raise RobotModelError(
            f"the paper's example needs a 2-joint planar arm; {robot.name!r} has "
            f"{model.njoints - 1} joints."
        )
    l1 = float(np.linalg.norm(model.jointPlacements[2].translation))
    l2 = float(np.linalg.norm(model.frames[robot.ee_frame_id].placement.translation))
    return l1, l2, float(model.inertias[1].mass), float(model.inertias[2].mass)


def _load(urdf: str, config: PaperConfig) -> Robot:
    return Robot.from_urdf(
        urdf, config.ee_frame, workspace="xy", gravity=(0.0, -config.gravity, 0.0)
    )


def build_robots(config: PaperConfig) -> tuple[Robot, Robot]:
    """The plant's arm and the controller's model ``(plant, model)``.

    The controller's model is the plant itself unless ``controller_m2_scale != 1`` (then an
    arm with ``m2 * controller_m2_scale``, same kinematics).

    Raises:
        RobotModelError: a user URDF whose lengths or masses differ from the config's.
    """
    wanted = (config.length, config.length, config.m1, config.m2)
    plant = _load(config.urdf, config)
    have = _planar_parameters(plant)
    if not np.allclose(have, wanted, rtol=1e-12, atol=0.0):
        packaged = "<robot" not in config.urdf and (
            Path(config.urdf).resolve() == PACKAGED_URDF.resolve()
        )
        if not packaged:
            raise RobotModelError(
                f"the URDF {config.urdf!r} has (l1, l2, m1, m2) = {have}, but the config asks "
                f"for {wanted}; pass matching --length/--m1/--m2 or omit --urdf."
            )
        text = planar_arm_urdf(2, lengths=config.length, masses=[config.m1, config.m2])
        plant = _load(text, config)
    if config.controller_m2_scale == 1.0:
        return plant, plant
    text = planar_arm_urdf(
        2, lengths=config.length, masses=[config.m1, config.m2 * config.controller_m2_scale]
    )
    return plant, _load(text, config)


def surface_centre(config: PaperConfig, t: float) -> tuple[float, float]:
    """Centre of the circle at time ``t`` (m): ``(0, 0)``, or ``(a sin(w t), 0)`` if moving."""
    if not config.moving:
        return 0.0, 0.0
    return config.moving_amplitude * math.sin(config.moving_frequency * t), 0.0


def make_constraint(config: PaperConfig) -> Constraint:
    """``Circle(radius=l)`` (tool inside), carried by an :class:`Oscillation` if moving."""
    circle = Circle(radius=config.length, side="inside")
    if not config.moving:
        return circle
    motion = Oscillation(
        direction=(1.0, 0.0, 0.0),
        amplitude=config.moving_amplitude,
        angular_frequency=config.moving_frequency,
    )
    return Moving(circle, motion)


def joint_reference(
    config: PaperConfig,
) -> Callable[[float], tuple[FloatArray, FloatArray, FloatArray]]:
    """``t -> (q_D, qd_D, qdd_D)`` of eqns 5.5-5.8 (ERRATA); ``q2D`` is the branch (unused
    by the controller, ``q2`` being dependent)."""
    l, amp, w = config.length, config.y_amplitude, config.y_frequency  # noqa: E741
    q2 = config.q2_branch
    half = 0.5 * q2  # -pi/3 on the paper's branch: the tip is at angle q1 + q2/2

    def reference(t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        s, c = math.sin(w * t), math.cos(w * t)
        y, yd, ydd = amp * l * s, amp * l * w * c, -amp * l * w * w * s
        phi = math.asin(y / l)  # q1D - pi/3 (eqn 5.6)
        cphi, sphi = math.cos(phi), math.sin(phi)
        q1 = phi - half
        q1d = yd / (l * cphi)  # eqn 5.7
        q1dd = (ydd / l + sphi * q1d * q1d) / cphi  # eqn 5.8
        return np.array([q1, q2]), np.array([q1d, 0.0]), np.array([q1dd, 0.0])

    return reference


def desired_wrench(
    config: PaperConfig, t: FloatArray | float, position: FloatArray, *, alpha: float | None = None
) -> FloatArray:
    """``omega_cD = alpha (l^2 + y^2) / l^3 [x, y]`` (N), ``(x, y)`` relative to the centre.

    Args:
        config: the configuration (``l``, ``alpha``, the surface motion).
        t: time(s) (s), scalar or (N,).
        position: tip position(s) (m), (2,)/(3,) or (N, 2)/(N, 3); only x, y are used.
        alpha: override ``config.alpha``.

    Returns:
        (2,) or (N, 2): the wrench ON the surface (outward, radial), workspace ``x, y``.
    """
    a = config.alpha if alpha is None else alpha
    l = config.length  # noqa: E741 - the paper's name
    p = np.asarray(position, dtype=float)
    tt = np.asarray(t, dtype=float)
    cx = (
        config.moving_amplitude * np.sin(config.moving_frequency * tt)
        if config.moving
        else np.zeros_like(tt)
    )
    x = p[..., 0] - cx
    y = p[..., 1]
    scale = a * (l * l + y * y) / l**3
    return np.asarray(np.stack([scale * x, scale * y], axis=-1), dtype=float)


def _force_reference(config: PaperConfig) -> WrenchFunction:
    a, l = config.alpha, config.length  # noqa: E741
    l3 = l**3

    def wrench(placement: pin.SE3, t: float) -> FloatArray:
        p = placement.translation
        cx, cy = surface_centre(config, t)
        x, y = float(p[0]) - cx, float(p[1]) - cy
        scale = a * (l * l + y * y) / l3
        return np.array([scale * x, scale * y])

    return WrenchFunction(wrench)


def make_controller(config: PaperConfig, model: Robot) -> MotionForceController:
    """Eqn 4.24 (16' unless ``surface_motion_terms`` is False) with ``q2`` = joint2 dependent."""
    return MotionForceController(
        model,
        make_constraint(config),
        JointFunction(joint_reference(config), model.nq),
        _force_reference(config),
        config.gains,
        partition=[model.joint_names[1]],
        surface_motion_terms=config.surface_motion_terms,
        manifold_options={"auto_repartition": False},
    )


def initial_state(
    config: PaperConfig, controller: MotionForceController
) -> tuple[FloatArray, FloatArray]:
    """``(q0, v0)`` on the surface with ``e(0) = e0`` and ``e'(0) = ed0``.

    ``q1(0) = q1D(0) - e0`` and ``qd1(0) = q1D_d(0) - ed0``; ``q2`` is solved on the circle by
    Newton (:meth:`ConstraintManifold.solve`, warm start the branch) and
    ``qd = J_g qd1 + gbar`` (eqn 3.5') keeps ``qd1`` exactly.
    """
    man = controller.manifold
    if man is None:  # pragma: no cover - make_controller always passes a constraint
        raise PaperConfigError("the paper's controller needs the circle constraint.")
    qD, vD, _ = joint_reference(config)(0.0)
    q = man.solve(np.array([qD[0] - config.e0, config.q2_branch]), 0.0)
    qd1 = vD[0] - config.ed0
    state = controller.robot.state_at(q, np.array([qd1, 0.0]))
    ms = man.evaluate(state, 0.0)
    v = ms.J_g @ np.array([qd1]) + ms.gbar
    return np.asarray(q, dtype=float), np.asarray(v, dtype=float)


def simulate(config: PaperConfig) -> SimulationLog:
    """One simulation of the configured task (no studies).

    Raises:
        ContactLostError: the contact was lost (e.g. sampled mode with ``K_F >= 1``).
    """
    plant, model = build_robots(config)
    ctrl = make_controller(config, model)
    q0, v0 = initial_state(config, ctrl)
    sim = Simulator(
        ctrl,
        plant=plant,
        mode="sampled" if config.mode == "sampled" else "continuous",
        dt=config.dt,
        control_period=config.control_period,
        substeps=config.substeps,
        baumgarte=config.baumgarte,
    )
    return sim.run(q0, v0, config.t_final, progress=config.progress)


def lti_solution(log: SimulationLog, config: PaperConfig) -> LTIErrorSolution:
    """Eqn 4.20's exact solution from the log's own initial ``e``, ``e'``, ``int e``."""
    g = config.gains
    kp, kd, ki = float(g.kp[0]), float(g.kd[0]), float(g.ki[0])
    return lti_error_solution(
        kp,
        kd,
        ki,
        float(log.e[0, 0]),
        float(log.e_dot[0, 0]),
        log.t - log.t[0],
        z0=float(log.integral[0, 0]),
    )


def force_error_norm(log: SimulationLog, config: PaperConfig) -> FloatArray:
    """``|omega_c - omega_cD(actual pose)|`` per row (N), ``omega_cD`` unprojected."""
    wd = desired_wrench(config, log.t, log.position)
    return np.asarray(np.linalg.norm(log.wrench - wd, axis=1), dtype=float)


def compute_metrics(
    log: SimulationLog, config: PaperConfig, lti: LTIErrorSolution | None = None
) -> dict[str, float]:
    """The main run's metrics.

    Returns:
        ``max_abs_error_vs_lti`` (rad, ``max |e - e_LTI|``), ``max_force_error`` (N,
        ``max |omega_c - omega_cD|`` at the actual pose), ``steady_force_error`` (N, the same
        over ``t >= steady_window_start``), ``max_constraint_residual`` (m^2, ``max |h|``),
        ``max_motion_leak`` (N m, ``max |J' omega_c|``, eqn 3.7), ``max_abs_error`` and
        ``final_abs_error`` (rad, ``|e|``).
    """
    lti = lti_solution(log, config) if lti is None else lti
    ferr = force_error_norm(log, config)
    steady = log.t >= log.t[0] + config.steady_window_start
    e = log.e[:, 0]
    return {
        "max_abs_error_vs_lti": float(np.max(np.abs(e - lti.e))),
        "max_force_error": float(np.max(ferr)),
        "steady_force_error": float(np.max(ferr[steady])),
        "max_constraint_residual": float(np.max(np.abs(log.h))),
        "max_motion_leak": float(np.max(log.motion_leak)),
        "max_abs_error": float(np.max(np.abs(e))),
        "final_abs_error": float(abs(e[-1])),
    }


RunResult = tuple[SimulationLog | None, str | None]
Runner = Callable[[PaperConfig], RunResult]


def _try_simulate(config: PaperConfig) -> RunResult:
    try:
        return simulate(config), None
    except MotionForceError as exc:
        return None, " ".join(str(exc).split())


def study_configs(config: PaperConfig) -> list[PaperConfig]:
    """The configurations the enabled studies simulate (in the order they report them)."""
    out: list[PaperConfig] = []
    if config.decoupling:
        out.append(config.replace(alpha=config.decoupling_alpha, kf=config.decoupling_kf))
    if config.mismatch:
        out += [
            config.replace(kf=float(kf), controller_m2_scale=config.mismatch_m2_scale)
            for kf in config.mismatch_kf
        ]
    if config.moving_study:
        out += [config.replace(moving=True, surface_motion_terms=terms) for terms in (True, False)]
    return out


def run_many(configs: Sequence[PaperConfig], jobs: int = 0) -> dict[PaperConfig, RunResult]:
    """Simulate independent configurations, in ``jobs`` processes (0: one per core).

    Each result is ``(log, None)`` or ``(None, message)`` for a run that raised a
    :class:`~motionforce.MotionForceError` (e.g. contact lost).
    """
    unique = list(dict.fromkeys(configs))
    workers = (os.cpu_count() or 1) if jobs == 0 else int(jobs)
    workers = max(1, min(workers, len(unique)))
    if workers == 1:
        return {c: _try_simulate(c) for c in unique}
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return dict(zip(unique, pool.map(_try_simulate, unique), strict=True))


# ---------------------------------------------------------------------- studies
def decoupling_study(
    config: PaperConfig, log: SimulationLog | None = None, runner: Runner = _try_simulate
) -> dict[str, Any]:
    """Rerun with ``alpha = decoupling_alpha`` and ``K_F = decoupling_kf``; compare ``e(t)``.

    Args:
        config: the base configuration.
        log: its simulation, if already run.
        runner: how to simulate a configuration (default: now, in this process).

    Returns:
        ``{"alpha", "kf", "max_diff"}`` (``max_diff`` in rad, None if a run failed, then
        ``"error"`` says why).
    """
    base = simulate(config) if log is None else log
    other, err = runner(config.replace(alpha=config.decoupling_alpha, kf=config.decoupling_kf))
    out: dict[str, Any] = {"alpha": config.decoupling_alpha, "kf": config.decoupling_kf}
    if other is None:
        out.update(max_diff=None, error=err)
    else:
        out["max_diff"] = float(np.max(np.abs(other.e[:, 0] - base.e[:, 0])))
    return out


def mismatch_study(
    config: PaperConfig,
    kf_values: Sequence[float] | None = None,
    m2_scale: float | None = None,
    runner: Runner = _try_simulate,
) -> list[dict[str, Any]]:
    """The controller's ``m2`` scaled (plant exact), one run per ``K_F``.

    Args:
        config: the base configuration.
        kf_values: default ``config.mismatch_kf`` (e.g. 0, 0.5, 2).
        m2_scale: default ``config.mismatch_m2_scale`` (1.2: 20% too heavy).
        runner: how to simulate a configuration (default: now, in this process).

    Returns:
        One dict per ``K_F``: ``kf``, ``m2_scale``, ``steady_force_error`` (N, ``max
        |omega_c - omega_cD|`` over ``t >= steady_window_start``), ``max_force_error`` (N),
        ``ratio_to_kf0`` (None without a ``K_F = 0`` run), ``predicted_ratio`` (``1 / (1 +
        K_F)``), and ``error`` when a run failed.
    """
    kfs = list(config.mismatch_kf if kf_values is None else kf_values)
    scale = config.mismatch_m2_scale if m2_scale is None else float(m2_scale)
    rows: list[dict[str, Any]] = []
    for kf in kfs:
        cfg = config.replace(kf=float(kf), controller_m2_scale=scale)
        log, err = runner(cfg)
        row: dict[str, Any] = {"kf": float(kf), "m2_scale": scale}
        if log is None:
            row.update(steady_force_error=None, max_force_error=None, error=err)
        else:
            m = compute_metrics(log, cfg)
            row.update(
                steady_force_error=m["steady_force_error"], max_force_error=m["max_force_error"]
            )
        rows.append(row)
    base = next(
        (r["steady_force_error"] for r in rows if r["kf"] == 0.0 and r["steady_force_error"]),
        None,
    )
    for r in rows:
        value = r["steady_force_error"]
        r["ratio_to_kf0"] = value / base if base is not None and value is not None else None
        r["predicted_ratio"] = 1.0 / (1.0 + r["kf"])
    return rows


def moving_surface_study(config: PaperConfig, runner: Runner = _try_simulate) -> dict[str, Any]:
    """The circle's centre moving as ``(a sin(w t), 0)``, with and without eqn 16'.

    Returns:
        ``amplitude`` (m), ``angular_frequency`` (rad/s) and, for ``with_16prime`` and
        ``without_16prime``: ``max_abs_error_vs_lti_*`` (rad), ``max_force_error_*`` (N),
        ``max_constraint_residual_*`` (m^2); ``error_*`` when a run failed.
    """
    out: dict[str, Any] = {
        "amplitude": config.moving_amplitude,
        "angular_frequency": config.moving_frequency,
    }
    for terms, sfx in ((True, "with_16prime"), (False, "without_16prime")):
        cfg = config.replace(moving=True, surface_motion_terms=terms)
        log, err = runner(cfg)
        if log is None:
            out[f"max_abs_error_vs_lti_{sfx}"] = None
            out[f"max_force_error_{sfx}"] = None
            out[f"max_constraint_residual_{sfx}"] = None
            out[f"error_{sfx}"] = err
            continue
        m = compute_metrics(log, cfg)
        out[f"max_abs_error_vs_lti_{sfx}"] = m["max_abs_error_vs_lti"]
        out[f"max_force_error_{sfx}"] = m["max_force_error"]
        out[f"max_constraint_residual_{sfx}"] = m["max_constraint_residual"]
    return out


# ---------------------------------------------------------------------- run and report
def run_paper(config: PaperConfig | None = None) -> PaperResult:
    """Simulate the Section 5 task, solve the LTI law, and run the enabled studies.

    The metrics dict holds :func:`compute_metrics`' values, ``decoupling_max_diff`` (rad) and
    ``decoupling`` (details), ``mismatch_study`` (:func:`mismatch_study`),
    ``moving_surface`` (:func:`moving_surface_study`), ``gains``, ``samples``,
    ``wall_time_s`` (main run), ``total_wall_time_s`` and ``config``; a disabled study
    gives None.

    Raises:
        MotionForceError: the main run failed (e.g. contact lost).
    """
    config = PaperConfig() if config is None else config
    start = time.perf_counter()
    log = simulate(config)
    wall = time.perf_counter() - start
    lti = lti_solution(log, config)
    metrics: dict[str, Any] = dict(compute_metrics(log, config, lti))
    g = config.gains
    metrics["gains"] = {
        "kp": float(g.kp[0]),
        "kd": float(g.kd[0]),
        "ki": float(g.ki[0]),
        "kf": float(g.kf[0]),
    }
    metrics["samples"] = int(log.t.size)
    metrics["wall_time_s"] = wall
    metrics["decoupling_max_diff"] = None
    metrics["decoupling"] = None
    done = run_many(study_configs(config), config.jobs)

    def runner(cfg: PaperConfig) -> RunResult:
        return done[cfg] if cfg in done else _try_simulate(cfg)

    if config.decoupling:
        dec = decoupling_study(config, log, runner)
        metrics["decoupling_max_diff"] = dec["max_diff"]
        metrics["decoupling"] = dec
    metrics["mismatch_study"] = mismatch_study(config, runner=runner) if config.mismatch else None
    metrics["moving_surface"] = (
        moving_surface_study(config, runner) if config.moving_study else None
    )
    metrics["total_wall_time_s"] = time.perf_counter() - start
    metrics["config"] = config.to_dict()
    return PaperResult(config=config, log=log, lti=lti, metrics=metrics)


def _json_ready(value: Any) -> Any:
    """Plain JSON types; NaN and infinities become None (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    return value


def circle_points(config: PaperConfig, t: float = 0.0, n: int = 361) -> FloatArray:
    """``n`` points (m) of the circle at time ``t``, shape (n, 2)."""
    cx, cy = surface_centre(config, t)
    theta = np.linspace(0.0, 2.0 * math.pi, n)
    return np.column_stack([cx + config.length * np.cos(theta), cy + config.length * np.sin(theta)])


def arm_poses(log: SimulationLog, config: PaperConfig, count: int = 6) -> FloatArray:
    """Base, elbow and tip (m) at ``count`` evenly spaced log rows, shape (count, 3, 2)."""
    rows = np.unique(np.linspace(0, log.t.size - 1, count).round().astype(int))
    q1 = log.q[rows, 0]
    poses = np.zeros((rows.size, 3, 2))
    poses[:, 1, 0] = config.length * np.cos(q1)
    poses[:, 1, 1] = config.length * np.sin(q1)
    poses[:, 2, :] = log.position[rows, :2]
    return poses


def figures(
    result: PaperResult, new_figure: Callable[[], Figure] | None = None
) -> dict[str, Figure]:
    """The four plots of a run, keyed by their file name (:data:`PLOT_NAMES`).

    Error against the LTI solution, force against ``omega_cD`` at the actual pose, constraint
    residual and motion leak, tip path with the circle and a few arm poses
    (:mod:`motionforce.plots`).

    Args:
        result: the run.
        new_figure: a factory of empty figures (e.g. ``matplotlib.pyplot.figure`` to show
            them); default standalone Agg figures.
    """
    from . import plots as mfplots

    cfg, log = result.config, result.log

    def fig() -> Figure | None:
        return None if new_figure is None else new_figure()

    label = "circle at t = 0" if cfg.moving else "circle x^2 + y^2 = l^2"
    drawn = (
        mfplots.plot_error_vs_lti(log, result.lti, fig=fig()),
        mfplots.plot_forces(log, desired=desired_wrench(cfg, log.t, log.position), fig=fig()),
        mfplots.plot_residual(log, fig=fig()),
        mfplots.plot_path(
            log,
            surface=circle_points(cfg),
            surface_label=label,
            links=arm_poses(log, cfg),
            fig=fig(),
        ),
    )
    return dict(zip(PLOT_NAMES, drawn, strict=True))


def write_outputs(
    result: PaperResult,
    out_dir: str | os.PathLike[str],
    *,
    plots: bool = True,
    replay: bool = True,
) -> dict[str, Path]:
    """Write ``trajectory.csv``, ``metrics.json``, (if ``plots``) the PNGs and (if
    ``replay``) ``replay.html`` to ``out_dir``.

    ``replay.html`` is one standalone page (no server needed) with the arm, the circle, the
    measured and desired force arrows and the tip trail, animated over the run
    (:func:`motionforce.viz.write_replay_html`).

    ``trajectory.csv`` starts with ``t,q1,q2,dq1,dq2,tau1,tau2,fx,fy,fdx,fdy,e,de,int_e``
    (:meth:`SimulationLog.columns`; then ``h``, ``lambda``, ``motion_leak``). The PNGs are
    the error against the LTI solution, the force against its reference, the constraint
    residual and the tip path on the circle (:mod:`motionforce.plots`).

    Returns:
        ``{file name: path}`` of everything written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    csv_path = out / CSV_NAME
    result.log.to_csv(csv_path)
    written[CSV_NAME] = csv_path
    metrics_path = out / METRICS_NAME
    metrics_path.write_text(
        json.dumps(_json_ready(result.metrics), indent=2, allow_nan=False) + "\n"
    )
    written[METRICS_NAME] = metrics_path
    if plots:
        for name, fig in figures(result).items():
            path = out / name
            fig.savefig(path, dpi=120)
            written[name] = path
    if replay:
        from .viz import write_replay_html  # meshcat is imported only when a view is asked

        path = out / REPLAY_NAME
        write_replay_html(
            build_robots(result.config)[0], make_constraint(result.config), result.log, path
        )
        written[REPLAY_NAME] = path
    return written


def _fmt(value: Any, spec: str = ".3g") -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return format(value, spec)
    return str(value)


def _table(rows: list[list[str]], indent: str = "  ") -> list[str]:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return [
        indent + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
        for r in rows
    ]


def format_summary(metrics: dict[str, Any]) -> str:
    """The summary table printed by ``motionforce paper`` (from the metrics dict)."""
    cfg = metrics["config"]
    g = metrics["gains"]
    mode = cfg["mode"]
    step = f"dt = {cfg['dt']:g} s" if mode == "continuous" else f"T = {cfg['control_period']:g} s"
    surface = "moving circle" if cfg["moving"] else "circle x^2 + y^2 = l^2"
    lines = [
        f"Section 5 reproduction: 2-link planar arm (l = {cfg['length']:g} m, m1 = "
        f"{cfg['m1']:g} kg, m2 = {cfg['m2']:g} kg) on the {surface}",
        f"{mode}, {step}, t_final = {cfg['t_final']:g} s; K_P = {g['kp']:g}, K_D = {g['kd']:g}, "
        f"K_I = {g['ki']:g}, K_F = {g['kf']:g}, alpha = {cfg['alpha']:g}"
        + ("" if cfg["surface_motion_terms"] else "; eqn 16' terms DROPPED")
        + (
            ""
            if cfg["controller_m2_scale"] == 1.0
            else f"; controller m2 x {cfg['controller_m2_scale']:g}"
        ),
        "",
    ]
    rows = [
        ["quantity", "value", "ideal (exact model, continuous)"],
        ["max |e - e_LTI| (rad), eqn 4.20", _fmt(metrics["max_abs_error_vs_lti"]), "0"],
        ["max |omega_c - omega_cD| (N)", _fmt(metrics["max_force_error"]), "0"],
        ["max |h| (m^2)", _fmt(metrics["max_constraint_residual"]), "0"],
        ["max |J' omega_c| (N m), eqn 3.7", _fmt(metrics["max_motion_leak"]), "0"],
        ["max |e| (rad)", _fmt(metrics["max_abs_error"]), ""],
    ]
    dec = metrics.get("decoupling")
    if dec is not None:
        rows.append(
            [
                f"decoupling: max |de| for alpha = {dec['alpha']:g}, K_F = {dec['kf']:g} (rad)",
                _fmt(dec["max_diff"]),
                "0",
            ]
        )
    mov = metrics.get("moving_surface")
    if mov is not None:
        rows.append(
            [
                "moving circle, with 16': max |e - e_LTI| (rad)",
                _fmt(mov["max_abs_error_vs_lti_with_16prime"]),
                "0",
            ]
        )
        rows.append(
            [
                "moving circle, without 16': max |e - e_LTI| (rad)",
                _fmt(mov["max_abs_error_vs_lti_without_16prime"]),
                ">> 0",
            ]
        )
    rows.append(["wall time, main run (s)", _fmt(metrics["wall_time_s"], ".2f"), ""])
    rows.append(["wall time, total (s)", _fmt(metrics["total_wall_time_s"], ".2f"), ""])
    lines += _table(rows)
    study = metrics.get("mismatch_study")
    if study:
        start = min(cfg["steady_start"], 0.5 * cfg["t_final"])
        lines += [
            "",
            f"model mismatch: controller m2 x {study[0]['m2_scale']:g}, plant exact; steady force "
            f"error = max |omega_c - omega_cD| for t in [{start:g}, {cfg['t_final']:g}] s",
        ]
        srows = [["K_F", "steady force error (N)", "ratio to K_F = 0", "predicted 1/(1+K_F)"]]
        for r in study:
            srows.append(
                [
                    f"{r['kf']:g}",
                    _fmt(r["steady_force_error"], ".6g") if "error" not in r else "failed",
                    _fmt(r["ratio_to_kf0"], ".6g"),
                    _fmt(r["predicted_ratio"], ".6g"),
                ]
            )
        lines += _table(srows)
    errors = [
        f"{name}: {msg}"
        for name, msg in (
            [("decoupling", (dec or {}).get("error"))]
            + [(f"mismatch K_F = {r['kf']:g}", r.get("error")) for r in (study or [])]
            + [(f"moving {k[6:]}", v) for k, v in (mov or {}).items() if k.startswith("error_")]
        )
        if msg
    ]
    if errors:
        lines += ["", "failed study runs:"] + [f"  {e}" for e in errors]
    return "\n".join(lines)


def run_and_report(
    config: PaperConfig,
    out_dir: str | os.PathLike[str],
    *,
    plots: bool = True,
    replay: bool = True,
    stream: TextIO | None = None,
) -> tuple[PaperResult, dict[str, Path]]:
    """:func:`run_paper`, :func:`write_outputs`, then print the summary and the files written.

    The single code path of ``motionforce paper`` and ``examples/paper_planar_arm.py``.
    """
    out = sys.stdout if stream is None else stream
    result = run_paper(config)
    written = write_outputs(result, out_dir, plots=plots, replay=replay)
    print(format_summary(result.metrics), file=out)
    print("", file=out)
    print(f"wrote {', '.join(written)} to {Path(out_dir)}", file=out)
    return result, written


# ---------------------------------------------------------------------- command-line options
def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


#: PaperConfig fields and their command-line option (the rest use ``--field-name``).
_OPTION_NAMES = {
    "surface_motion_terms": "--no-16prime",
    "controller_m2_scale": "--m2-scale",
    "decoupling": "--no-decoupling",
    "mismatch": "--no-mismatch",
    "moving_study": "--no-moving-study",
    "ee_frame": "--ee",
}

_HELP = {
    "urdf": "the plant's URDF (default: the packaged planar arm)",
    "ee_frame": "tip frame of the URDF (default: ee)",
    "length": "link length l = circle radius (m)",
    "m1": "point mass of link 1 (kg)",
    "m2": "point mass of link 2 (kg)",
    "gravity": "gravity g along -y (m/s^2)",
    "alpha": "force scale: omega_cD = alpha (l^2 + y^2) / l^3 [x, y] (N)",
    "y_amplitude": "y_PD = A l sin(w t): A (-)",
    "y_frequency": "y_PD = A l sin(w t): w (rad/s)",
    "branch": "q2 = branch * 2 pi / 3 (-1: the paper's)",
    "poles": "closed-loop error poles (1/s), 3 (PID) or 2 (PD)",
    "kf": "force feedback gain K_F",
    "surface_motion_terms": "drop the moving-surface terms of eqn 16'",
    "controller_m2_scale": "the controller's m2 is m2 * this (model mismatch)",
    "e0": "initial error e(0) = q1D(0) - q1(0) (rad)",
    "ed0": "initial error rate e'(0) (rad/s)",
    "t_final": "simulated time (s)",
    "dt": "RK4 step, continuous mode (s)",
    "mode": "continuous (RK4, force loop exact) or sampled (ZOH at --control-period)",
    "control_period": "controller period, sampled mode (s)",
    "substeps": "plant RK4 steps per control period, sampled mode",
    "baumgarte": "constraint stabilisation rate (1/s)",
    "progress": "show progress bars",
    "moving": "main run on the moving circle, centre (a sin(w t), 0)",
    "moving_amplitude": "moving circle: a (m)",
    "moving_frequency": "moving circle: w (rad/s)",
    "decoupling": "skip the decoupling study",
    "decoupling_alpha": "decoupling study: alpha of the second run (N)",
    "decoupling_kf": "decoupling study: K_F of the second run",
    "mismatch": "skip the model-mismatch study",
    "mismatch_kf": "mismatch study: K_F values",
    "mismatch_m2_scale": "mismatch study: controller m2 scale",
    "moving_study": "skip the moving-surface study (with/without eqn 16')",
    "steady_start": "start of the steady force-error window (s), clipped to t_final / 2",
    "jobs": "processes for the studies (0: one per CPU core, 1: no subprocesses)",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare ``--out``, ``--no-plots`` and one option per :class:`PaperConfig` field."""
    defaults = PaperConfig()
    parser.add_argument(
        "--out",
        metavar="DIR",
        default="out/paper",
        help="output folder (created; default out/paper)",
    )
    parser.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    parser.add_argument(
        "--no-replay", action="store_true", help="do not write replay.html (meshcat animation)"
    )
    for f in dataclasses.fields(PaperConfig):
        name = f.name
        flag = _OPTION_NAMES.get(name, _flag(name))
        default = getattr(defaults, name)
        text = _HELP[name]
        if isinstance(default, bool):
            action = "store_false" if flag.startswith("--no-") else "store_true"
            parser.add_argument(flag, dest=name, action=action, default=default, help=text)
        elif isinstance(default, tuple):
            parser.add_argument(
                flag,
                dest=name,
                type=float,
                nargs="+",
                metavar="X",
                default=list(default),
                help=f"{text} (default: {' '.join(f'{x:g}' for x in default)})",
            )
        elif name == "mode":
            parser.add_argument(flag, dest=name, choices=_MODES, default=default, help=text)
        elif name == "branch":
            parser.add_argument(
                flag, dest=name, type=int, choices=(-1, 1), default=default, help=text
            )
        elif isinstance(default, int):
            parser.add_argument(
                flag,
                dest=name,
                type=int,
                metavar="N",
                default=default,
                help=f"{text} (default: {default})",
            )
        elif isinstance(default, float):
            parser.add_argument(
                flag,
                dest=name,
                type=float,
                metavar="X",
                default=default,
                help=f"{text} (default: {default:g})",
            )
        else:
            metavar = "FRAME" if name == "ee_frame" else "PATH"
            parser.add_argument(flag, dest=name, metavar=metavar, default=default, help=text)


def config_from_args(args: argparse.Namespace) -> PaperConfig:
    """The :class:`PaperConfig` of parsed :func:`add_arguments` options.

    Raises:
        PaperConfigError: an out-of-range value.
    """
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(PaperConfig)}
    for name in ("poles", "mismatch_kf"):
        values[name] = tuple(values[name])
    return PaperConfig(**values)

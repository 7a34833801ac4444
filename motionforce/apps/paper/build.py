"""Build the paper's Section 5 task: its configuration, the arm, the circle, the references,
the controller, the initial state, and one simulation (:func:`simulate`).

The task and its equations are described in :mod:`motionforce.apps.paper`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..._validation import FloatArray
from ...constraints.base import Constraint
from ...constraints.circle import Circle
from ...constraints.motion import Oscillation
from ...constraints.moving import Moving
from ...controller import MotionForceController
from ...errors import PaperConfigError, RobotModelError
from ...gains import Gains
from ...log import SimulationLog
from ...references import JointFunction, WrenchFunction
from ...robot import Robot
from ...simulation import Simulator
from ...urdf_tools import planar_arm_urdf

__all__ = [
    "MODES",
    "PACKAGED_URDF",
    "PaperConfig",
    "build_robots",
    "desired_wrench",
    "initial_state",
    "joint_reference",
    "make_constraint",
    "make_controller",
    "simulate",
    "surface_centre",
]

#: The paper's arm shipped with the package (``l = 1`` m, ``m1 = m2 = 1`` kg).
PACKAGED_URDF = Path(str(files("motionforce") / "data" / "planar_2dof.urdf"))

#: The simulation modes.
MODES = ("continuous", "sampled")


@dataclass(frozen=True)
class PaperConfig:
    """Every parameter of the Section 5 reproduction (defaults: the paper's values).

    Arm and task:

    * ``urdf``: the plant's URDF, a path or the URDF text (default: the packaged arm). If its
      link lengths or masses differ from ``length``, ``m1``, ``m2`` the packaged file
      is replaced by ``planar_arm_urdf(2, lengths=length, masses=[m1, m2])``; a user
      URDF must match them.
    * ``ee_frame``: the tip frame.
    * ``length``: ``l``, link length and circle radius (m).
    * ``m1, m2``: point masses at the distal link ends (kg).
    * ``gravity``: ``g`` (m/s^2), along ``-y``.
    * ``alpha``: force scale (N): ``omega_cD = alpha (l^2 + y^2) / l^3 [x, y]``.
    * ``y_amplitude, y_frequency``: ``y_PD(t) = y_amplitude l sin(y_frequency t)`` (-, rad/s).
    * ``branch``: ``-1`` for ``q2 = -2 pi/3`` (the paper's), ``+1`` for ``+2 pi/3``.

    Controller:

    * ``poles``: closed-loop error poles (1/s), 3 (PID) or 2 (PD) negative reals.
    * ``kf``: force feedback gain ``K_F`` (-).
    * ``surface_motion_terms``: keep eqn 16' (False drops the moving-surface terms).
    * ``controller_m2_scale``: the controller's model uses ``m2 * controller_m2_scale``.

    Initial state:

    * ``e0, ed0``: ``e(0) = q1D(0) - q1(0)`` (rad) and ``e'(0)`` (rad/s).

    Simulation:

    * ``t_final``: simulated time (s).
    * ``dt``: RK4 step (s, continuous mode).
    * ``mode``: ``"continuous"`` or ``"sampled"``.
    * ``control_period``: controller period (s, sampled mode).
    * ``substeps``: plant RK4 steps per period (sampled mode).
    * ``baumgarte``: constraint stabilisation rate (1/s).
    * ``progress``: show progress bars.

    Surface:

    * ``moving``: the circle's centre moves as
      ``(moving_amplitude sin(moving_frequency t), 0)`` (m, rad/s) in the main run.

    Studies:

    * ``decoupling, decoupling_alpha, decoupling_kf``: rerun with these ``alpha``, ``K_F``.
    * ``mismatch, mismatch_kf, mismatch_m2_scale``: the model-error study.
    * ``moving_study``: run the moving surface with and without the 16' terms.
    * ``sampled_kf_study, sampled_kf, sampled_t_final``: the sampled-time ``K_F`` study
      (sampled mode at ``control_period``, the mismatch's mass error, these ``K_F`` over
      ``sampled_t_final`` s; ``K_F >= 1`` loses contact).
    * ``steady_start``: start (s) of the window of the "steady" force error; clipped to
      ``t_final / 2`` for short runs.
    * ``jobs``: processes for the studies' simulations, which run as sweeps
      (:mod:`motionforce.sweep`; 0: one per CPU core, 1: in this process). The main run
      always runs alone first, so its wall time is honest.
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
    sampled_kf_study: bool = True
    sampled_kf: tuple[float, ...] = (0.0, 0.5, 0.9, 1.1, 2.0)
    sampled_t_final: float = 0.5
    steady_start: float = 5.0
    jobs: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "poles", tuple(float(p) for p in self.poles))
        object.__setattr__(self, "mismatch_kf", tuple(float(k) for k in self.mismatch_kf))
        object.__setattr__(self, "sampled_kf", tuple(float(k) for k in self.sampled_kf))
        positive = {
            "length": self.length,
            "m1": self.m1,
            "m2": self.m2,
            "t_final": self.t_final,
            "dt": self.dt,
            "control_period": self.control_period,
            "controller_m2_scale": self.controller_m2_scale,
            "mismatch_m2_scale": self.mismatch_m2_scale,
            "sampled_t_final": self.sampled_t_final,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0):
                raise PaperConfigError(
                    f"{name} must be a positive number, got {value!r}; pass a finite value > 0 "
                    f"(the default is {getattr(PaperConfig, name)!r})."
                )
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
                raise PaperConfigError(
                    f"{name} must be a finite number, got {value!r}; pass a finite value "
                    f"(the default is {getattr(PaperConfig, name)!r})."
                )
        for name, value in (("kf", self.kf), ("decoupling_kf", self.decoupling_kf)):
            if not (math.isfinite(value) and value >= 0):
                raise PaperConfigError(
                    f"{name} must be a finite gain >= 0, got {value!r}; pass e.g. 0.5 (K_F < 1 "
                    "keeps a sampled loop stable)."
                )
        if any(not (math.isfinite(k) and k >= 0) for k in self.mismatch_kf):
            raise PaperConfigError(
                f"mismatch_kf must be finite gains >= 0, got {list(self.mismatch_kf)}; pass e.g. "
                "0 0.5 2 (the default)."
            )
        if any(not (math.isfinite(k) and k >= 0) for k in self.sampled_kf):
            raise PaperConfigError(
                f"sampled_kf must be finite gains >= 0, got {list(self.sampled_kf)}; pass e.g. "
                "0 0.5 0.9 1.1 2 (the default)."
            )
        if not 0.0 <= abs(self.y_amplitude) < 1.0:
            raise PaperConfigError(
                f"|y_amplitude| must be < 1 (y_PD = y_amplitude l sin t stays on the circle, "
                f"asin defined), got {self.y_amplitude!r}."
            )
        if self.branch not in (-1, 1):
            raise PaperConfigError(
                f"branch must be -1 (q2 = -2 pi/3, the paper's) or +1 (q2 = +2 pi/3), got "
                f"{self.branch!r}; pass one of those."
            )
        if not (isinstance(self.jobs, int) and self.jobs >= 0):
            raise PaperConfigError(
                f"jobs must be an integer >= 0 (0: one process per core), got {self.jobs!r}."
            )
        if len(self.poles) not in (2, 3) or any(not p < 0 for p in self.poles):
            raise PaperConfigError(
                f"poles must be 2 or 3 negative reals (1/s), got {list(self.poles)}."
            )
        if self.mode not in MODES:
            raise PaperConfigError(
                f"mode must be one of {MODES}, got {self.mode!r}; pass 'continuous' (the "
                "paper's setting) or 'sampled'."
            )
        if not isinstance(self.substeps, int) or self.substeps < 1:
            raise PaperConfigError(
                f"substeps must be a positive integer, got {self.substeps!r}; pass e.g. 4 "
                "(the default)."
            )
        if not (math.isfinite(self.baumgarte) and self.baumgarte >= 0):
            raise PaperConfigError(
                f"baumgarte must be a finite rate >= 0 (1/s), got {self.baumgarte!r}; pass e.g. "
                "20 (the default) or 0 to turn the stabilisation off."
            )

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
    """``t -> (q_D, qd_D, qdd_D)`` of eqns 5.5-5.8 (5.7-5.8 corrected, ``docs/method.md``);
    ``q2D`` is the branch (unused by the controller, ``q2`` being dependent)."""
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
        x, y, _ = placement.translation.tolist()
        if config.moving:
            cx, cy = surface_centre(config, t)
            x, y = x - cx, y - cy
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

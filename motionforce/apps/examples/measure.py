"""Run and measure the worked examples: :class:`ScenarioOptions` (how to run),
:func:`run_scenario` (simulate and measure), :class:`TrackingFigures` (the figures after
the transient) and the registry :data:`EXAMPLES`.

The figures are :mod:`motionforce.analysis` measurements; the orientation error and the
pressing force, which need the reference's pose and the surface normal, are computed here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from ... import analysis
from ..._validation import FloatArray
from ...controller import MotionForceController
from ...errors import InvalidReferenceError, ScenarioError
from ...filters import LowPassWrenchFilter
from ...log import SimulationLog
from ...simulation import Simulator
from .build import (
    Scenario,
    build_custom_surface,
    build_panda_moving_plane,
    build_panda_polish_table,
    build_ur5_flat_face,
    build_ur5_sphere_latitude,
)

__all__ = [
    "EXAMPLES",
    "MODES",
    "PLANTS",
    "Example",
    "Mode",
    "Plant",
    "ScenarioOptions",
    "ScenarioResult",
    "TrackingFigures",
    "custom_surface",
    "measure",
    "panda_moving_plane",
    "panda_polish_table",
    "run_example",
    "run_scenario",
    "ur5_flat_face",
    "ur5_sphere_latitude",
]

Mode = Literal["continuous", "sampled"]
MODES: tuple[Mode, ...] = ("continuous", "sampled")
Plant = Literal["ideal", "mujoco"]
PLANTS: tuple[Plant, ...] = ("ideal", "mujoco")


# ---------------------------------------------------------------------- data classes
@dataclass(frozen=True)
class ScenarioOptions:
    """How to run an example (the same for every example).

    Attributes:
        mode: ``"continuous"`` (RK4 at ``dt``, the force loop solved exactly) or
            ``"sampled"`` (controller every ``control_period`` with the wrench measured at
            the sample instant, zero-order hold, ``substeps`` plant RK4 steps per period).
        t_final: simulated time, s; default the path's duration. On a moving surface it
            may not exceed the duration (the reference is not defined after it).
        dt: RK4 step of the continuous mode, s.
        control_period: controller period of the sampled mode, s.
        substeps: plant RK4 steps per control period (sampled mode).
        wrench_filter: sampled mode only: filter the measured wrench with
            :meth:`LowPassWrenchFilter.deadbeat(K_F) <motionforce.LowPassWrenchFilter.deadbeat>`
            (it cancels the sampled force loop's pole ``-K_F``).
        initial_error: initial joint error ``e(0) = q1D(0) - q1(0)`` on every independent
            coordinate, rad (0: start exactly on the reference).
        settle_tolerance: the transient ends when the LTI law predicts ``max |e| <=`` this
            (rad) for the rest of the run (and not before the force ramp has ended).
        plant: ``"ideal"`` (the package's :class:`~motionforce.Simulator`: the rigid,
            frictionless contact of the controller's own model) or ``"mujoco"``
            (:func:`motionforce.plants.mujoco.run_on_mujoco`: MuJoCo's compliant contact,
            the tool and surface of :attr:`Scenario.mujoco <.build.Scenario.mujoco>`, RK4 at
            1 ms; install ``motionforce[mujoco]``). MuJoCo runs the sampled loop only:
            ``plant="mujoco"`` needs ``mode="sampled"`` (``substeps`` and ``dt`` are not
            used there; ``control_period`` must be a whole number of milliseconds).
    """

    mode: Mode = "continuous"
    t_final: float | None = None
    dt: float = 1e-3
    control_period: float = 1e-3
    substeps: int = 4
    wrench_filter: bool = False
    initial_error: float = 1e-3
    settle_tolerance: float = 1e-7
    plant: Plant = "ideal"

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ScenarioError(
                f"mode must be 'continuous' or 'sampled', got {self.mode!r}; pass one of those."
            )
        if self.plant not in PLANTS:
            raise ScenarioError(
                f"plant must be 'ideal' or 'mujoco', got {self.plant!r}; pass one of those."
            )
        if self.plant == "mujoco" and self.mode != "sampled":
            raise ScenarioError(
                f"the MuJoCo plant runs the sampled loop only, got mode={self.mode!r}; pass "
                "mode='sampled' (on the command line: --mode sampled, or leave --mode out)."
            )
        if self.t_final is not None and not (math.isfinite(self.t_final) and self.t_final > 0.0):
            raise ScenarioError(
                f"t_final must be a finite time > 0 s, got {self.t_final!r}; pass e.g. 2.0, or "
                "None for the whole path."
            )
        for name in ("dt", "control_period", "settle_tolerance"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ScenarioError(
                    f"{name} must be a finite number > 0, got {value!r}; pass e.g. "
                    f"{getattr(ScenarioOptions, name)!r} (the default)."
                )
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ScenarioError(
                f"substeps must be a positive integer, got {self.substeps!r}; pass e.g. 4 "
                "(the default)."
            )
        if not (math.isfinite(self.initial_error) and abs(self.initial_error) < 0.5):
            raise ScenarioError(
                f"initial_error must be a small angle (|e0| < 0.5 rad), got {self.initial_error!r}."
            )


@dataclass(frozen=True)
class TrackingFigures:
    """The figures of one run, measured after the transient (window ``t >= transient_end``).

    Attributes:
        transient_end: start of the measurement window, s.
        samples: number of logged instants in the window (0: the run ended before it;
            the window figures are then NaN).
        position_rms, position_max: ``|p - p_D|``, m.
        orientation_rms, orientation_max: angle of ``R_D' R``, rad.
        force_rms, force_max: ``|f_D - f|`` (force part of ``Pi_f omega_cD - omega_c``), N.
        moment_rms, moment_max: moment part of the same, N m (0 without rotational rows).
        normal_force_mean: mean pressing force ``-n . f`` in the window, N.
        lti_deviation: ``max |e - e_LTI|`` over the run up to the first re-partition (rad):
            how far the motion error is from the LTI law of eqn 4.20.
        lti_window: the time span that deviation covers, s.
        saturation_count: logged instants with a saturated joint torque (whole run).
        contact_loss_steps: MuJoCo steps after the start without an acting tool contact
            while pressing (:attr:`MujocoLog.contact_loss_steps
            <motionforce.plants.mujoco.MujocoLog.contact_loss_steps>`); 0 on the ideal
            plant, whose contact cannot open (the run stops with an error instead).
        penetration_mean: mean depth of the tool in the MuJoCo surface in the window
            (``-h``), m; 0 on the ideal plant (rigid contact).
    """

    transient_end: float
    samples: int
    position_rms: float
    position_max: float
    orientation_rms: float
    orientation_max: float
    force_rms: float
    force_max: float
    moment_rms: float
    moment_max: float
    normal_force_mean: float
    lti_deviation: float
    lti_window: float
    saturation_count: int
    contact_loss_steps: int = 0
    penetration_mean: float = 0.0


@dataclass
class ScenarioResult:
    """One simulated example: the log, the error time series and the figures.

    Attributes:
        scenario: the set-up.
        options: how it was run.
        log: the simulation log.
        position_error: ``|p - p_D|`` per logged instant (N,), m.
        orientation_error: angle of ``R_D' R`` per logged instant (N,), rad.
        force_error: force part of the wrench error (N,), N.
        moment_error: moment part of the wrench error (N,), N m.
        normal_force: pressing force ``-n . f`` (N,), N.
        desired_position: ``p_D(t)`` (N, 3), m, world frame.
        lti_e: the LTI solution of eqn 4.20 for every ``q1`` coordinate (N, l), rad.
        figures: the figures after the transient.
        runtime: wall time of the simulation, s.
        metadata: ``t_final`` (simulated time, s) and ``steps`` (logged steps).
    """

    scenario: Scenario
    options: ScenarioOptions
    log: SimulationLog
    position_error: FloatArray
    orientation_error: FloatArray
    force_error: FloatArray
    moment_error: FloatArray
    normal_force: FloatArray
    desired_position: FloatArray
    lti_e: FloatArray
    figures: TrackingFigures
    runtime: float
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.scenario.name


# ---------------------------------------------------------------------- simulate & measure
def _initial_state(
    scenario: Scenario, controller: MotionForceController, error: float
) -> tuple[FloatArray, FloatArray]:
    """``(q0, v0)`` on the surface: the reference's start, ``q1`` offset by ``-error``.

    Every joint is moved by ``-error`` rad, then the dependent joints are solved back onto
    the surface (Newton, eqn 3.4'), so ``e(0) = error`` on every ``q1`` coordinate; the
    velocity is the reference's, corrected to be admissible (``A v + h_t = 0``).
    """
    ref, robot = scenario.reference, scenario.robot
    t0 = ref.t0
    start = ref.sample(t0)
    man = controller.manifold
    if man is None:  # pragma: no cover - every example is constrained
        raise ScenarioError("the example has no constraint")
    q = np.asarray(pin.integrate(robot.model, start.q, np.full(robot.nv, -error)), dtype=float)
    q = man.solve(q, t0)
    q, v = man.project(q, t0, start.v)
    return q, v


def _penetration(log: SimulationLog, window: np.ndarray, row: int) -> float:
    """Mean ``-h`` of the surface row in the window on MuJoCo (m); 0 on the rigid plant."""
    if not np.any(window):
        return math.nan
    if getattr(log, "penetration", None) is None:  # not a MujocoLog: the rigid contact
        return 0.0
    return float(np.mean(-log.h[window, row]))


def measure(
    scenario: Scenario, log: SimulationLog, options: ScenarioOptions
) -> tuple[TrackingFigures, dict[str, FloatArray]]:
    """The error time series of a run and its :class:`TrackingFigures`.

    The transient ends at the end of the force ramp or when the LTI law of eqn 4.20 from
    the logged initial error settles to ``options.settle_tolerance``
    (:func:`motionforce.analysis.lti_settling_time`), whichever is later.

    Returns:
        ``(figures, series)`` with series ``position_error``, ``orientation_error``,
        ``force_error``, ``moment_error``, ``normal_force``, ``desired_position`` and
        ``lti_e`` (see :class:`ScenarioResult`).
    """
    robot, ref, c = scenario.robot, scenario.reference, scenario.constraint
    model, data, fid = robot.model, robot.model.createData(), robot.ee_frame_id
    n = log.t.size
    ori_err = np.zeros(n)
    pressing = np.zeros(n)
    p_des = np.zeros((n, 3))
    surface_row = next((i for i, u in enumerate(c.unilateral) if u), 0)
    ws = log.workspace
    lin = [j for j, a in enumerate(ws) if not a.startswith("r")]
    for i in range(n):
        t = float(log.t[i])
        pin.forwardKinematics(model, data, ref.sample(t).q)
        pin.updateFramePlacement(model, data, fid)
        R_des = np.array(data.oMf[fid].rotation)
        pin.forwardKinematics(model, data, log.q[i])
        pin.updateFramePlacement(model, data, fid)
        M = pin.SE3(data.oMf[fid])
        p_des[i] = ref.desired_position(t)
        ori_err[i] = float(np.linalg.norm(pin.log3(R_des.T @ M.rotation)))
        g = np.asarray(c.jacobian(M, t), dtype=float)[surface_row, :3]
        normal = g / np.linalg.norm(g)
        force = np.zeros(3)
        for j in lin:
            force["xyz".index(ws[j])] = log.wrench[i, j]
        pressing[i] = -float(normal @ force)
    pos_err = analysis.position_error_series(log, p_des)
    f_err = analysis.force_error_series(log, part="force")
    m_err = analysis.force_error_series(log, part="moment")
    lti = analysis.lti_comparison(log, scenario.gains, with_integral=False)
    t0 = float(log.t[0])
    settle = t0 + analysis.lti_settling_time(
        scenario.gains,
        log.e[0],
        log.e_dot[0],
        options.settle_tolerance,
        step=float(log.t[1] - log.t[0]) if n > 1 else 1e-3,
        horizon=float(log.t[-1]) - t0,
    )
    start = max(settle, scenario.ramp_time + t0)
    window = analysis.window(log.t, start)
    pos = analysis.error_stats(pos_err, window)
    ori = analysis.error_stats(ori_err, window)
    frc = analysis.error_stats(f_err, window)
    mom = analysis.error_stats(m_err, window)
    figures = TrackingFigures(
        transient_end=start,
        samples=pos.samples,
        position_rms=pos.rms,
        position_max=pos.max,
        orientation_rms=ori.rms,
        orientation_max=ori.max,
        force_rms=frc.rms,
        force_max=frc.max,
        moment_rms=mom.rms,
        moment_max=mom.max,
        normal_force_mean=float(np.mean(pressing[window])) if np.any(window) else math.nan,
        lti_deviation=lti.deviation,
        lti_window=lti.window,
        saturation_count=log.saturation_count,
        contact_loss_steps=int(getattr(log, "contact_loss_steps", 0)),
        penetration_mean=_penetration(log, window, surface_row),
    )
    series = {
        "position_error": pos_err,
        "orientation_error": ori_err,
        "force_error": f_err,
        "moment_error": m_err,
        "normal_force": pressing,
        "desired_position": p_des,
        "lti_e": lti.e_lti,
    }
    return figures, series


def run_scenario(scenario: Scenario, options: ScenarioOptions | None = None) -> ScenarioResult:
    """Simulate an example with the given options and measure it.

    With ``options.plant == "mujoco"`` the example runs on MuJoCo
    (:func:`motionforce.plants.mujoco.run_on_mujoco` with :attr:`Scenario.mujoco
    <.build.Scenario.mujoco>`) from the same initial state; its log is measured the same way.

    Raises:
        InvalidReferenceError: ``t_final`` past the end of the path on a moving surface.
        ContactLostError, SimulationError: from the simulation.
        MissingDependencyError: ``plant="mujoco"`` without MuJoCo installed.
        PlantModelError, PlantOptionError: from the MuJoCo plant.
    """
    opts = options or ScenarioOptions()
    ref = scenario.reference
    t0 = ref.t0
    end = t0 + ref.duration
    t_final = end if opts.t_final is None else t0 + opts.t_final
    sampled = opts.mode == "sampled"
    if not scenario.constraint.is_stationary:
        if t_final > end + 1e-12:
            raise InvalidReferenceError(
                f"t_final = {t_final - t0:g} s is past the end of the path ({ref.duration:g} s) "
                "on a moving surface, where the reference is not defined; use a shorter t_final."
            )
        # the simulator runs round((t_final - t0) / step) whole steps: stay inside the window
        step = opts.control_period if sampled else opts.dt
        t_final = t0 + step * math.floor((t_final - t0) / step + 1e-9)
    kf = float(np.max(scenario.gains.kf))
    controller = MotionForceController(
        scenario.robot,
        scenario.constraint,
        ref,
        scenario.force,
        scenario.gains,
        wrench_filter=LowPassWrenchFilter.deadbeat(kf)
        if (sampled and opts.wrench_filter)
        else None,
        control_period=opts.control_period if sampled else None,
    )
    q0, v0 = _initial_state(scenario, controller, opts.initial_error)
    start = time.perf_counter()
    log: SimulationLog
    if opts.plant == "mujoco":
        from ...plants.mujoco import run_on_mujoco  # the optional extra, on first use

        log = run_on_mujoco(
            scenario.robot,
            scenario.constraint,
            controller,
            t_final,
            control_period=opts.control_period,
            q0=q0,
            v0=v0,
            t0=t0,
            **scenario.mujoco.plant_options(),
        )
    else:
        sim = Simulator(
            controller,
            mode=opts.mode,
            dt=opts.dt,
            control_period=opts.control_period,
            substeps=opts.substeps,
        )
        log = sim.run(q0, v0, t_final, t0=t0)
    runtime = time.perf_counter() - start
    figs, series = measure(scenario, log, opts)
    return ScenarioResult(
        scenario=scenario,
        options=opts,
        log=log,
        position_error=series["position_error"],
        orientation_error=series["orientation_error"],
        force_error=series["force_error"],
        moment_error=series["moment_error"],
        normal_force=series["normal_force"],
        desired_position=series["desired_position"],
        lti_e=series["lti_e"],
        figures=figs,
        runtime=runtime,
        metadata={"t_final": t_final - t0, "steps": int(log.t.size - 1)},
    )


def panda_polish_table(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_panda_polish_table` with ``options``."""
    return run_scenario(build_panda_polish_table(), options)


def ur5_sphere_latitude(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_ur5_sphere_latitude` with ``options``."""
    return run_scenario(build_ur5_sphere_latitude(), options)


def panda_moving_plane(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_panda_moving_plane` with ``options``."""
    return run_scenario(build_panda_moving_plane(), options)


def ur5_flat_face(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_ur5_flat_face` with ``options``."""
    return run_scenario(build_ur5_flat_face(), options)


def custom_surface(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_custom_surface` with ``options``."""
    return run_scenario(build_custom_surface(), options)


@dataclass(frozen=True)
class Example:
    """A registered example: its builder, its run function and a one-line summary."""

    build: Callable[[], Scenario]
    run: Callable[[ScenarioOptions | None], ScenarioResult]
    summary: str


#: The examples by name (the names of ``examples/NAME.py`` and ``motionforce example NAME``).
EXAMPLES: dict[str, Example] = {
    "panda_polish_table": Example(
        build_panda_polish_table,
        panda_polish_table,
        "Panda polishing a table: circle at 0.2 m/s, 10 N",
    ),
    "ur5_sphere_latitude": Example(
        build_ur5_sphere_latitude,
        ur5_sphere_latitude,
        "UR5 tracing a latitude circle on a ball r = 0.3 m, 15 N",
    ),
    "panda_moving_plane": Example(
        build_panda_moving_plane,
        panda_moving_plane,
        "Panda on a plane oscillating 2 cm at 0.5 Hz, 10 N (eqn 16')",
    ),
    "ur5_flat_face": Example(
        build_ur5_flat_face,
        ur5_flat_face,
        "UR5 flat tool face on a table (m = 3): 15 N, zero tilt moments",
    ),
    "custom_surface": Example(
        build_custom_surface,
        custom_surface,
        "user FunctionConstraint sine floor under a URDF-literal 6-joint arm, 10 N",
    ),
}


def run_example(name: str, options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run the example ``name`` (a key of :data:`EXAMPLES`).

    Raises:
        ScenarioError: an unknown name (the message lists the known ones).
    """
    if name not in EXAMPLES:
        raise ScenarioError(f"unknown example {name!r}; choose from {sorted(EXAMPLES)}.")
    return EXAMPLES[name].run(options)

"""The task-space examples: paths on surfaces under the motion/force controller (eqn 4.24).

The shared runner of ``motionforce example NAME``, split by role:

* :mod:`.build`: a builder per example (``build_NAME``) that sets up the robot, the
  surface, the task reference (:class:`~motionforce.task_space.TaskReference`: a path on
  the surface, a time scaling and an orientation rule turned into ``q_D(t)``) and the force
  reference;
* :mod:`.measure`: :func:`run_scenario` simulates and measures (:mod:`motionforce.analysis`),
  a function ``NAME`` builds and runs each example, :data:`EXAMPLES` registers them;
* :mod:`.report`: the table, the plots, the files, :func:`run_and_report`;
* :mod:`.cli`: the command-line options.

Each ``examples/NAME.py`` writes the same task as a flat script with the loop a user writes;
``tests/test_examples.py`` runs each script and checks its figures against
:func:`run_scenario`'s. The examples:

* ``panda_polish_table``: the Panda (fingers locked) polishes a table: a circle of radius
  0.1 m at 0.2 m/s cruise speed (trapezoidal scaling), tool axis along the normal, 10 N.
* ``ur5_sphere_latitude``: the UR5 traces a latitude circle (30 deg from the top) on a
  ball of radius 0.3 m at 0.2 m/s with 15 N, tool axis towards the centre.
* ``panda_moving_plane``: the Panda polishes a plane that oscillates 2 cm at 0.5 Hz along
  its normal (eqn 3.1', the moving-surface terms of eqn 16'); the circle is given in the
  plane's own frame, 10 N.
* ``ur5_flat_face``: the UR5 presses a flat tool face on a plane
  (:class:`~motionforce.constraints.FlatFaceOnPlane`, ``m = 3``: the normal distance and
  two tilts) along a figure eight (or a raster), with 15 N and zero tilt moments.
* ``custom_surface``: a user-written surface, the sine-wave floor
  ``z = z0 + a sin(k x)`` as a :class:`~motionforce.constraints.FunctionConstraint` (with
  analytic derivatives, or numerical ones), on a 6-joint arm from a URDF file
  (:func:`spatial_arm_urdf`), 10 N, quintic time scaling.

Every run starts at the reference's initial configuration, optionally with an initial
joint error (``initial_error`` rad on every independent coordinate ``q1``; the dependent
ones are solved on the surface). The figures (:class:`TrackingFigures`) are measured after
the transient: from the end of the force ramp or the time at which the LTI error law
(eqn 4.20) predicts ``max |e| <= settle_tolerance``, whichever is later. Quantities:

* position error ``|p - p_D|`` (m), ``p`` the end-effector origin, ``p_D`` the path point
  (world frame; for a moving surface ``p_D = M_s(t) p(s(t))``);
* orientation error: the angle (rad) of ``R_D' R``, ``R_D`` the end-effector rotation at
  ``q_D(t)`` (the reference's pose, spin about the tool axis included);
* force error ``|f_D - f|`` (N) and moment error (N m) of ``Pi_f omega_cD - omega_c``
  (the wrench ON the surface, :mod:`motionforce.conventions`);
* the pressing force ``-n . f`` (N) along the unit normal of the first surface row.

In continuous mode (RK4, force loop solved exactly) the motion error follows eqn 4.20
(:attr:`TrackingFigures.lti_deviation`) and the force error vanishes; in sampled mode
(controller at ``control_period``, wrench measured at the sample instant, i.e. one period
late, zero-order hold) both are small but non-zero.

``ScenarioOptions(plant="mujoco", mode="sampled")`` (``motionforce example NAME --plant
mujoco``) runs the same controller, from the same initial state, against MuJoCo
(:func:`motionforce.plants.mujoco.run_on_mujoco`: compliant contact, RK4 at 1 ms), with
each example's :class:`MujocoSettings`: a 15 mm tool sphere and the stiff frictionless
contact by default; solimp ``0.95 0.99`` on the moving plane and ``0.9 0.95`` on the
curved surfaces (the ball, the sine floor); a 40 x 40 mm
:class:`~motionforce.plants.contact.ToolFace` for the flat face; a height field of the sine
floor (0.5 mm grid, :func:`sine_floor_height`) for the custom surface. The log is measured
the same way, with the penetration and the contact losses added.
"""

from __future__ import annotations

from .build import (
    MUJOCO_TOOL_RADIUS,
    PANDA_LOCKED_JOINTS,
    SPATIAL_ARM_POSTURE,
    UR5_POSTURE,
    MujocoSettings,
    Scenario,
    build_custom_surface,
    build_panda_moving_plane,
    build_panda_polish_table,
    build_ur5_flat_face,
    build_ur5_sphere_latitude,
    figure_eight_on_plane,
    sine_floor,
    sine_floor_height,
    spatial_arm_urdf,
    trapezoidal_for_speed,
)
from .cli import add_arguments, options_from_args
from .measure import (
    EXAMPLES,
    MODES,
    PLANTS,
    Example,
    ScenarioOptions,
    ScenarioResult,
    TrackingFigures,
    custom_surface,
    measure,
    panda_moving_plane,
    panda_polish_table,
    run_example,
    run_scenario,
    ur5_flat_face,
    ur5_sphere_latitude,
)
from .report import (
    CSV_NAME,
    FIGURES_NAME,
    figures,
    format_figures,
    plant_description,
    run_and_report,
    show,
    write_outputs,
)

__all__ = [
    "CSV_NAME",
    "EXAMPLES",
    "FIGURES_NAME",
    "MODES",
    "MUJOCO_TOOL_RADIUS",
    "PANDA_LOCKED_JOINTS",
    "PLANTS",
    "SPATIAL_ARM_POSTURE",
    "UR5_POSTURE",
    "Example",
    "MujocoSettings",
    "Scenario",
    "ScenarioOptions",
    "ScenarioResult",
    "TrackingFigures",
    "add_arguments",
    "build_custom_surface",
    "build_panda_moving_plane",
    "build_panda_polish_table",
    "build_ur5_flat_face",
    "build_ur5_sphere_latitude",
    "custom_surface",
    "figure_eight_on_plane",
    "figures",
    "format_figures",
    "measure",
    "options_from_args",
    "plant_description",
    "panda_moving_plane",
    "panda_polish_table",
    "run_and_report",
    "run_example",
    "run_scenario",
    "show",
    "sine_floor",
    "sine_floor_height",
    "spatial_arm_urdf",
    "trapezoidal_for_speed",
    "ur5_flat_face",
    "ur5_sphere_latitude",
    "write_outputs",
]

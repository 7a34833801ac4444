"""The paper's illustration example (Section 5): a 2-link planar arm on a circle.

The code path of ``motionforce paper``, split by role:

* :mod:`.build`: :class:`PaperConfig` (every parameter), the arm, the circle, the
  references, the controller, the initial state, :func:`simulate`;
* :mod:`.measure`: the metrics (:mod:`motionforce.analysis`), the studies, :func:`run_paper`;
* :mod:`.studies`: the studies as sweeps (:mod:`motionforce.sweep`), the ``paper`` builder;
* :mod:`.report`: plots, ``trajectory.csv``, ``metrics.json``, ``replay.html``, the summary
  table, :func:`run_and_report`;
* :mod:`.cli`: the command-line options (one per :class:`PaperConfig` field).

``examples/paper_planar_arm.py`` writes the same task as a flat script, and its test holds
the two together.

The task (Section 5, with the corrected equations of ``docs/method.md``). Craig's arm (two
links of length ``l``, point masses ``m1``, ``m2`` at the distal ends, gravity ``g`` along ``-y``)
keeps its tip ``P`` inside the circle ``x^2 + y^2 = l^2`` (:class:`~.constraints.Circle`,
``side="inside"``: ``h = l^2 - x^2 - y^2`` in m^2, positive in free space), moves so that
``y_PD(t) = 0.5 l sin t`` and presses outward with the radial wrench (ON the surface,
:mod:`motionforce.conventions`)::

    omega_cD(x, y) = alpha (l^2 + y^2) / l^3 [x, y]'         (N; magnitude alpha (1 + y^2/l^2))

evaluated at the ACTUAL tip position. On the branch ``q2 = -2 pi / 3`` (eqn 5.5), so
``J_g = [1 0]'`` and ``Jdot_g = 0``, the joint reference is (eqns 5.6-5.8, corrected 5.7-5.8)::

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

* sampled-time ``K_F``: sampled mode at 1 kHz with the mismatch's mass error, several ``K_F``;
  ``K_F >= 1`` loses contact (Remark 4.3, ``docs/sampled-time.md``).

The studies run as sweeps of :mod:`motionforce.sweep` (:mod:`.studies`), on one executor
(``--jobs``). In sampled mode (Remark 4.3, and the sampled-time caution of ``docs/method.md``)
``K_F >= 1`` diverges; a study run that loses contact is recorded with its error message
instead of stopping the others.
"""

from .build import (
    MODES,
    PACKAGED_URDF,
    PaperConfig,
    build_robots,
    desired_wrench,
    initial_state,
    joint_reference,
    make_constraint,
    make_controller,
    simulate,
    surface_centre,
)
from .cli import add_arguments, config_from_args
from .measure import (
    PaperResult,
    compute_metrics,
    decoupling_study,
    lti_solution,
    mismatch_study,
    moving_surface_study,
    run_paper,
    run_sweeps,
    sampled_kf_study,
    study_executor,
)
from .report import (
    CSV_NAME,
    METRICS_NAME,
    PLOT_NAMES,
    REPLAY_NAME,
    arm_poses,
    circle_points,
    figures,
    format_summary,
    run_and_report,
    write_outputs,
)
from .studies import (
    PAPER,
    decoupling_sweep,
    mismatch_sweep,
    moving_sweep,
    paper_builder,
    paper_metric,
    sampled_kf_sweep,
)

__all__ = [
    "CSV_NAME",
    "METRICS_NAME",
    "MODES",
    "PACKAGED_URDF",
    "PAPER",
    "PLOT_NAMES",
    "REPLAY_NAME",
    "PaperConfig",
    "PaperResult",
    "add_arguments",
    "arm_poses",
    "build_robots",
    "circle_points",
    "compute_metrics",
    "config_from_args",
    "decoupling_study",
    "decoupling_sweep",
    "desired_wrench",
    "figures",
    "format_summary",
    "initial_state",
    "joint_reference",
    "lti_solution",
    "make_constraint",
    "make_controller",
    "paper_builder",
    "paper_metric",
    "mismatch_study",
    "mismatch_sweep",
    "moving_surface_study",
    "moving_sweep",
    "run_and_report",
    "run_paper",
    "run_sweeps",
    "sampled_kf_study",
    "sampled_kf_sweep",
    "simulate",
    "study_executor",
    "surface_centre",
    "write_outputs",
]

"""Report the paper's Section 5 reproduction: the plots, ``trajectory.csv``, ``metrics.json``,
``replay.html``, the summary table, and :func:`run_and_report` (the code path of
``motionforce paper``).
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np

from ..._validation import FloatArray
from ...log import SimulationLog
from .._common import check_output_dir, json_ready, table
from .build import PaperConfig, build_robots, desired_wrench, make_constraint, surface_centre
from .measure import PaperResult, run_paper

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "CSV_NAME",
    "METRICS_NAME",
    "PLOT_NAMES",
    "REPLAY_NAME",
    "arm_poses",
    "circle_points",
    "figures",
    "format_summary",
    "run_and_report",
    "write_outputs",
]

#: Files written by :func:`write_outputs` (the PNGs only when plots are on).
CSV_NAME = "trajectory.csv"
METRICS_NAME = "metrics.json"
REPLAY_NAME = "replay.html"
PLOT_NAMES = ("error_vs_lti.png", "forces.png", "residual.png", "path.png")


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
    from ... import plots as mfplots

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
        json.dumps(json_ready(result.metrics), indent=2, allow_nan=False) + "\n"
    )
    written[METRICS_NAME] = metrics_path
    if plots:
        for name, fig in figures(result).items():
            path = out / name
            fig.savefig(path, dpi=120)
            written[name] = path
    if replay:
        from ...viz import write_replay_html  # meshcat is imported only when a view is asked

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
    lines += table(rows)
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
        lines += table(srows)
    sampled = metrics.get("sampled_kf_study")
    if sampled:
        lines += [
            "",
            f"sampled-time K_F: sampled at {cfg['control_period']:g} s, controller m2 x "
            f"{sampled[0]['m2_scale']:g}, {cfg['sampled_t_final']:g} s; the sampled force loop "
            "is stable for K_F < 1",
        ]
        krows = [["K_F", "max force error (N)", "kept contact", "predicted stable"]]
        for r in sampled:
            krows.append(
                [
                    f"{r['kf']:g}",
                    _fmt(r["max_force_error"], ".6g") if r["stable"] else "lost contact",
                    "yes" if r["stable"] else "no",
                    "yes" if r["predicted_stable"] else "no",
                ]
            )
        lines += table(krows)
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

    The code path of ``motionforce paper``.

    Raises:
        OutputPathError: ``out_dir`` cannot be created or written (checked first).
        MotionForceError: the main run failed.
    """
    out = sys.stdout if stream is None else stream
    check_output_dir(out_dir)  # before the minutes of simulation, not after
    result = run_paper(config)
    written = write_outputs(result, out_dir, plots=plots, replay=replay)
    print(format_summary(result.metrics), file=out)
    print("", file=out)
    print(f"wrote {', '.join(written)} to {Path(out_dir)}", file=out)
    return result, written

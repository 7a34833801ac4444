"""Plots of a :class:`~motionforce.log.SimulationLog` (matplotlib, headless).

Each helper draws into a :class:`matplotlib.figure.Figure` and returns it; pass ``path`` to
also save it (the format follows the file suffix, e.g. ``.png``, rendered by Agg). By
default a standalone ``Figure`` is created without :mod:`matplotlib.pyplot`, so the helpers
need no display and leave pyplot's global state alone; pass ``fig=plt.figure()`` to get a
figure pyplot can show.

Quantities follow :mod:`motionforce.conventions`: time in s, joint errors in rad (m for
prismatic joints), wrenches in N / N m as exerted ON the surface, constraint residuals in
the constraint's own units (m^2 for :class:`~motionforce.constraints.Circle`'s squared form).
Logarithmic axes show absolute values floored at :data:`LOG_FLOOR`, so that exact zeros
stay visible.

Helpers and their layout:

* :func:`plot_error_vs_lti`: 2 axes, ``e`` and the LTI solution (eqn 4.20; 2 lines), then
  ``|e - e_LTI|`` (1 line, log scale).
* :func:`plot_forces`: one axis per workspace component with ``omega_c`` and ``omega_cD``
  (2 lines each), then ``|omega_c - omega_cD|`` (1 line, log scale).
* :func:`plot_residual`: 2 axes, ``|h_i|`` and ``|hdot_i|`` per constraint row (``2 m``
  lines, log scale), then the motion leak ``|J' omega_c|`` (eqn 3.7; 1 line, log scale).
* :func:`plot_path`: 1 axis, the end-effector path in a coordinate plane (1 line), its start
  and end (2 marker lines) and, optionally, the surface (1 more line) and arm poses (one
  line each).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ._validation import FloatArray
from .conventions import AXES
from .errors import ShapeError
from .log import SimulationLog
from .lti import LTIErrorSolution

__all__ = ["LOG_FLOOR", "plot_error_vs_lti", "plot_forces", "plot_path", "plot_residual"]

#: Smallest value drawn on logarithmic axes (absolute values below it are drawn at it).
LOG_FLOOR = 1e-18

_DPI = 120


def _figure(fig: Figure | None, nrows: int, height: float) -> tuple[Figure, list[Axes]]:
    """``fig`` (cleared) or a new standalone Figure, with ``nrows`` stacked axes sharing x."""
    if fig is None:
        fig = Figure(figsize=(8.0, height), layout="constrained")
    else:
        fig.clear()
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _floored(values: FloatArray) -> FloatArray:
    return np.asarray(np.maximum(np.abs(values), LOG_FLOOR), dtype=float)


def _finish(fig: Figure, path: str | os.PathLike[str] | None) -> Figure:
    if path is not None:
        fig.savefig(os.fspath(path), dpi=_DPI)
    return fig


def _wrench_labels(workspace: Sequence[str]) -> list[tuple[str, str]]:
    """``(symbol, unit)`` per workspace component: ``f_x`` in N, ``m_z`` in N m."""
    out = []
    for axis in workspace:
        if axis.startswith("r"):
            out.append((f"m_{axis[1]}", "N m"))
        else:
            out.append((f"f_{axis}", "N"))
    return out


def plot_error_vs_lti(
    log: SimulationLog,
    lti: LTIErrorSolution,
    *,
    index: int = 0,
    path: str | os.PathLike[str] | None = None,
    fig: Figure | None = None,
    title: str | None = None,
) -> Figure:
    """The simulated motion error ``e = q1D - q1`` (eqn 4.18) against the LTI solution.

    Args:
        log: the simulation.
        lti: ``lti_error_solution(...)`` sampled at ``log.t - log.t[0]`` (eqn 4.20), for the
            same initial state.
        index: which independent coordinate of ``log.e`` to plot.
        path: save the figure there (e.g. ``error_vs_lti.png``).
        fig: draw into this figure instead of a new one.
        title: figure title.

    Returns:
        The figure: 2 axes, ``e`` and ``e_LTI`` (rad), then ``|e - e_LTI|`` (log scale).

    Raises:
        ShapeError: ``index`` out of range or ``lti`` on a different time grid.
    """
    if not 0 <= index < log.e.shape[1]:
        raise ShapeError(f"index {index} is out of range for {log.e.shape[1]} error columns.")
    if np.shape(lti.e) != log.t.shape:
        raise ShapeError(
            f"the LTI solution has {np.size(lti.e)} samples but the log has {log.t.size}; "
            "sample it at log.t - log.t[0]."
        )
    fig, (ax_e, ax_d) = _figure(fig, 2, 5.5)
    e = log.e[:, index]
    ax_e.plot(log.t, e, label="simulated e(t)")
    ax_e.plot(log.t, lti.e, "--", label="LTI solution (eqn 4.20)")
    ax_e.set_ylabel("e = q1D - q1 (rad)")
    ax_e.legend(loc="best")
    ax_e.grid(True, alpha=0.3)
    ax_d.semilogy(log.t, _floored(e - lti.e), color="C3")
    ax_d.set_ylabel("|e - e_LTI| (rad)")
    ax_d.set_xlabel("t (s)")
    ax_d.grid(True, which="both", alpha=0.3)
    fig.suptitle(title or "Motion error against the LTI error law")
    return _finish(fig, path)


def plot_forces(
    log: SimulationLog,
    *,
    desired: FloatArray | None = None,
    path: str | os.PathLike[str] | None = None,
    fig: Figure | None = None,
    title: str | None = None,
) -> Figure:
    """The contact wrench ``omega_c`` (ON the surface) against the desired ``omega_cD``.

    Args:
        log: the simulation (``log.wrench`` is plotted).
        desired: the desired wrench (N, k); default ``log.wrench_desired`` (``Pi_f omega_cD``
            at the actual pose).
        path: save the figure there.
        fig: draw into this figure instead of a new one.
        title: figure title.

    Returns:
        The figure: one axis per workspace component (``omega_c`` and ``omega_cD``, N or
        N m), then the error norm ``|omega_c - omega_cD|`` (log scale).

    Raises:
        ShapeError: ``desired`` of the wrong shape.
    """
    wd = log.wrench_desired if desired is None else np.asarray(desired, dtype=float)
    if wd.shape != log.wrench.shape:
        raise ShapeError(f"desired has shape {wd.shape}, expected {log.wrench.shape}.")
    labels = _wrench_labels(log.workspace)
    k = log.wrench.shape[1]
    fig, axes = _figure(fig, k + 1, 2.0 * (k + 1) + 0.8)
    for j, (symbol, unit) in enumerate(labels):
        ax = axes[j]
        ax.plot(log.t, log.wrench[:, j], label=f"omega_c {symbol}")
        ax.plot(log.t, wd[:, j], "--", label=f"omega_cD {symbol}")
        ax.set_ylabel(f"{symbol} ({unit})")
        ax.legend(loc="best")
        ax.grid(True, alpha=0.3)
    err = np.linalg.norm(log.wrench - wd, axis=1)
    axes[k].semilogy(log.t, _floored(err), color="C3")
    axes[k].set_ylabel("|omega_c - omega_cD| (N)")
    axes[k].set_xlabel("t (s)")
    axes[k].grid(True, which="both", alpha=0.3)
    fig.suptitle(title or "Contact wrench on the surface against its reference")
    return _finish(fig, path)


def plot_residual(
    log: SimulationLog,
    *,
    path: str | os.PathLike[str] | None = None,
    fig: Figure | None = None,
    title: str | None = None,
) -> Figure:
    """The constraint residual ``|h|``, its rate ``|hdot|`` and the motion leak.

    Args:
        log: the simulation (with ``m >= 1`` constraint rows).
        path: save the figure there.
        fig: draw into this figure instead of a new one.
        title: figure title.

    Returns:
        The figure: 2 axes, ``|h_i|`` and ``|hdot_i|`` per row (units of ``h`` and per s),
        then ``|J' omega_c|`` (eqn 3.7, N m), both on log scales.

    Raises:
        ShapeError: the log has no constraint rows.
    """
    m = log.h.shape[1]
    if m == 0:
        raise ShapeError("the log has no constraint rows (free motion): nothing to plot.")
    fig, (ax_h, ax_l) = _figure(fig, 2, 5.5)
    for i in range(m):
        sfx = "" if m == 1 else f"_{i + 1}"
        ax_h.semilogy(log.t, _floored(log.h[:, i]), label=f"|h{sfx}|")
        ax_h.semilogy(log.t, _floored(log.hdot[:, i]), "--", label=f"|hdot{sfx}| (per s)")
    ax_h.set_ylabel("constraint residual")
    ax_h.legend(loc="best")
    ax_h.grid(True, which="both", alpha=0.3)
    ax_l.semilogy(log.t, _floored(log.motion_leak), color="C3")
    ax_l.set_ylabel("|J' omega_c| (N m)")
    ax_l.set_xlabel("t (s)")
    ax_l.grid(True, which="both", alpha=0.3)
    fig.suptitle(title or "Constraint residual and motion-subspace leak of the contact wrench")
    return _finish(fig, path)


def plot_path(
    log: SimulationLog,
    *,
    plane: tuple[str, str] = ("x", "y"),
    surface: FloatArray | None = None,
    surface_label: str = "surface",
    links: FloatArray | None = None,
    path: str | os.PathLike[str] | None = None,
    fig: Figure | None = None,
    title: str | None = None,
) -> Figure:
    """The end-effector path (world frame, m) in a coordinate plane, with the surface.

    Args:
        log: the simulation (``log.position`` is plotted).
        plane: the two world axes of the plane, from ``x, y, z``.
        surface: optional points of the surface's trace in that plane, shape (M, 2), m.
        surface_label: legend text of the surface.
        links: optional poses of the arm to draw, shape (K, P, 2), m: K polylines of P
            points each (e.g. base, elbow, tip at K instants).
        path: save the figure there.
        fig: draw into this figure instead of a new one.
        title: figure title.

    Returns:
        The figure: 1 axis (equal aspect) with the path, its start and end markers and,
        if given, the surface (1 line) and the arm poses (K lines).

    Raises:
        ShapeError: unknown plane axes, ``surface`` not of shape (M, 2) or ``links`` not
            of shape (K, P, 2).
    """
    if len(plane) != 2 or any(a not in AXES[:3] for a in plane) or plane[0] == plane[1]:
        raise ShapeError(f"plane must be two distinct axes from x, y, z, got {plane!r}.")
    i, j = AXES.index(plane[0]), AXES.index(plane[1])
    if fig is None:
        fig = Figure(figsize=(6.0, 6.0), layout="constrained")
    else:
        fig.clear()
    ax = fig.subplots()
    if surface is not None:
        pts = np.asarray(surface, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ShapeError(f"surface must have shape (M, 2), got {pts.shape}.")
        ax.plot(pts[:, 0], pts[:, 1], color="0.6", lw=3.0, alpha=0.6, label=surface_label)
    if links is not None:
        poses = np.asarray(links, dtype=float)
        if poses.ndim != 3 or poses.shape[2] != 2:
            raise ShapeError(f"links must have shape (K, P, 2), got {poses.shape}.")
        for n, pose in enumerate(poses):
            ax.plot(
                pose[:, 0],
                pose[:, 1],
                "-o",
                color="0.35",
                lw=1.0,
                ms=3.0,
                alpha=0.5,
                label="arm" if n == 0 else None,
            )
    p = log.position
    ax.plot(p[:, i], p[:, j], color="C0", label="end-effector path")
    ax.plot(p[:1, i], p[:1, j], "o", color="C2", label=f"start (t = {log.t[0]:.3g} s)")
    ax.plot(p[-1:, i], p[-1:, j], "s", color="C3", label=f"end (t = {log.t[-1]:.3g} s)")
    ax.set_xlabel(f"{plane[0]} (m)")
    ax.set_ylabel(f"{plane[1]} (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    fig.suptitle(title or "End-effector path")
    return _finish(fig, path)

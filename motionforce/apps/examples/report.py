"""Report a worked example's run: the table of figures, the plots, ``trajectory.csv`` and
``figures.json``, and :func:`run_and_report` (the code path of ``motionforce example NAME``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, TextIO

import numpy as np

from .._common import check_output_dir, json_ready
from .build import Scenario
from .measure import ScenarioOptions, ScenarioResult, run_example, run_scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "CSV_NAME",
    "FIGURES_NAME",
    "figures",
    "format_figures",
    "plant_description",
    "run_and_report",
    "show",
    "write_outputs",
]

#: Files written by :func:`write_outputs` (besides the PNGs of :func:`figures`).
CSV_NAME = "trajectory.csv"
FIGURES_NAME = "figures.json"


# ---------------------------------------------------------------------- reporting
def _fmt(value: float, unit: str, spec: str = ".3g") -> str:
    if isinstance(value, float) and math.isnan(value):
        return "n/a"
    return f"{format(value, spec)} {unit}".rstrip()


def format_figures(result: ScenarioResult) -> str:
    """The table printed after a run: the set-up, then the figures after the transient."""
    f, o, s = result.figures, result.options, result.scenario
    mode: str = o.mode
    if o.mode == "sampled":
        mode += f" at {1.0 / o.control_period:g} Hz" + (
            ", deadbeat wrench filter" if o.wrench_filter else ", no wrench filter"
        )
    else:
        mode += f" (RK4, dt = {o.dt:g} s)"
    rows = [
        ["example", s.name],
        ["task", s.title],
        ["robot", f"{s.robot.name} (nv = {s.robot.nv}, m = {s.constraint.dim})"],
        ["plant", plant_description(result)],
        ["mode", mode],
        ["simulated", f"{result.metadata.get('t_final', math.nan):g} s in {result.runtime:.2f} s"],
        ["reference built in", f"{s.build_time:.2f} s"],
        ["initial error", f"{o.initial_error:g} rad on each q1"],
        ["transient ends", f"{f.transient_end:.3g} s ({f.samples} samples after)"],
        ["position error", f"RMS {_fmt(f.position_rms, 'm')}, max {_fmt(f.position_max, 'm')}"],
        [
            "orientation error",
            f"RMS {_fmt(f.orientation_rms, 'rad')}, max {_fmt(f.orientation_max, 'rad')}",
        ],
        ["force error", f"RMS {_fmt(f.force_rms, 'N')}, max {_fmt(f.force_max, 'N')}"],
    ]
    if s.constraint.dim > 1 or any(a.startswith("r") for a in result.log.workspace):
        rows.append(
            ["moment error", f"RMS {_fmt(f.moment_rms, 'N m')}, max {_fmt(f.moment_max, 'N m')}"]
        )
    rows += [
        [
            "pressing force",
            f"mean {_fmt(f.normal_force_mean, 'N', '.6g')} (desired {s.normal_force:g} N)",
        ],
        ["|e - e_LTI| (eqn 4.20)", f"max {_fmt(f.lti_deviation, 'rad')} over {f.lti_window:.3g} s"],
        ["torque saturation", f"{f.saturation_count} instants"],
    ]
    if o.plant == "mujoco":
        rows += [
            ["penetration", f"mean {_fmt(f.penetration_mean, 'm')} (-h after the transient)"],
            ["contact losses", f"{f.contact_loss_steps} MuJoCo steps after the start"],
        ]
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"  {k.ljust(width)}  {v}" for k, v in rows)


def plant_description(result: ScenarioResult) -> str:
    """Which plant ran: the ideal rigid contact, or MuJoCo with its tool and contact."""
    if result.options.plant != "mujoco":
        return "ideal (motionforce Simulator: rigid, frictionless contact)"
    step = getattr(result.log, "timestep", math.nan)
    return f"MuJoCo (RK4 at {step:g} s; {result.scenario.mujoco.describe()})"


def figures(
    result: ScenarioResult, new_figure: Callable[[], Figure] | None = None
) -> dict[str, Figure]:
    """The plots of a run, keyed by file name: tracking errors, forces, path.

    * ``tracking.png``: position error (m) and orientation error (rad), log scale, with
      the end of the transient marked;
    * ``forces.png``: :func:`motionforce.plots.plot_forces` (wrench against ``omega_cD``);
    * ``path.png``: :func:`motionforce.plots.plot_path`, the end-effector path with the
      desired one.

    Args:
        result: the run.
        new_figure: a factory of empty figures (e.g. ``matplotlib.pyplot.figure`` to show
            them); default standalone Agg figures.
    """
    from matplotlib.figure import Figure as _Figure

    from ... import plots as mfplots

    def fig() -> Figure | None:
        return None if new_figure is None else new_figure()

    t = result.log.t
    tracking = fig()
    if tracking is None:
        tracking = _Figure(figsize=(8.0, 5.5), layout="constrained")
    else:
        tracking.clear()
    ax_p, ax_o = tracking.subplots(2, 1, sharex=True)
    floor = mfplots.LOG_FLOOR
    ax_p.semilogy(t, np.maximum(result.position_error, floor), label="|p - p_D|")
    ax_p.set_ylabel("position error (m)")
    ax_o.semilogy(t, np.maximum(result.orientation_error, floor), color="C1", label="angle(R_D' R)")
    ax_o.set_ylabel("orientation error (rad)")
    ax_o.set_xlabel("t (s)")
    for ax in (ax_p, ax_o):
        ax.axvline(result.figures.transient_end, color="k", ls=":", label="end of transient")
        ax.legend(loc="best")
        ax.grid(True, which="both", alpha=0.3)
    where = "MuJoCo" if result.options.plant == "mujoco" else result.options.mode
    tracking.suptitle(f"{result.name}: task-space tracking ({where})")
    plane = result.scenario.plot_plane
    axes = "xyz"
    desired = result.desired_position[:, [axes.index(plane[0]), axes.index(plane[1])]]
    return {
        "tracking.png": tracking,
        "forces.png": mfplots.plot_forces(
            result.log, fig=fig(), title=f"{result.name}: contact wrench ON the surface"
        ),
        "path.png": mfplots.plot_path(
            result.log,
            plane=plane,
            surface=desired,
            surface_label="desired path p_D(t)",
            fig=fig(),
            title=f"{result.name}: end-effector path",
        ),
    }


def write_outputs(
    result: ScenarioResult, out_dir: str | FilePath, *, plots: bool = True
) -> dict[str, FilePath]:
    """Write ``trajectory.csv`` (:meth:`SimulationLog.to_csv`), ``figures.json`` (the
    figures, options and run times) and, if ``plots``, the PNGs of :func:`figures`.

    Returns:
        ``{file name: path}`` of everything written.
    """
    out = FilePath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, FilePath] = {}
    result.log.to_csv(out / CSV_NAME)
    written[CSV_NAME] = out / CSV_NAME
    payload = {
        "example": result.name,
        "title": result.scenario.title,
        "plant": plant_description(result),
        "options": dataclasses.asdict(result.options),
        "figures": dataclasses.asdict(result.figures),
        "runtime_s": result.runtime,
        "reference_build_s": result.scenario.build_time,
        **result.metadata,
    }
    (out / FIGURES_NAME).write_text(
        json.dumps(json_ready(payload), indent=2, allow_nan=False) + "\n"
    )
    written[FIGURES_NAME] = out / FIGURES_NAME
    if plots:
        for name, fig in figures(result).items():
            fig.savefig(out / name, dpi=120)
            written[name] = out / name
    return written


def run_and_report(
    example: str | Scenario,
    options: ScenarioOptions | None = None,
    out_dir: str | FilePath | None = None,
    *,
    plots: bool = True,
    stream: TextIO | None = None,
) -> ScenarioResult:
    """Run an example, print its table and, with ``out_dir``, write the files.

    The code path of ``motionforce example NAME``.

    Args:
        example: a name of :data:`EXAMPLES` (built with its defaults) or a built
            :class:`Scenario` (e.g. ``build_custom_surface(numerical_derivatives=True)``).
        options: how to run it.
        out_dir: write ``trajectory.csv``, ``figures.json`` and the PNGs there.
        plots: with ``out_dir``, write the PNGs.
        stream: where to print (default stdout).

    Raises:
        OutputPathError: ``out_dir`` cannot be created or written (checked first).
        ScenarioError: an unknown example name.
    """
    out = sys.stdout if stream is None else stream
    if out_dir is not None:
        check_output_dir(out_dir)  # before the simulation, not after
    if isinstance(example, Scenario):
        result = run_scenario(example, options)
    else:
        result = run_example(example, options)
    print(format_figures(result), file=out)
    if out_dir is not None:
        written = write_outputs(result, out_dir, plots=plots)
        print(f"\nwrote {', '.join(written)} to {FilePath(out_dir)}", file=out)
    return result


def show(result: ScenarioResult) -> None:
    """Open the plots of :func:`figures` in matplotlib windows (blocks until closed)."""
    import matplotlib.pyplot as plt

    figures(result, new_figure=lambda: plt.figure(figsize=(8, 6), layout="constrained"))
    plt.show()

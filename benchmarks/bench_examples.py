"""Tracking and force figures of the task-space examples, continuous and sampled at 1 kHz.

For each example of :mod:`motionforce.apps.examples` (built once: the reference's inverse
kinematics), three runs from the same initial state:

* ``continuous``: RK4 at 1 ms, the force loop solved exactly (the paper's setting);
* ``sampled``: the controller at 1 kHz with the wrench measured at the sample instant
  (one period late), zero-order hold, 4 plant substeps, no measurement filter;
* ``sampled+filter``: the same with :meth:`LowPassWrenchFilter.deadbeat(K_F)
  <motionforce.LowPassWrenchFilter.deadbeat>` on the measured wrench.

The table gives, after the transient (the end of the force ramp, or the time at which the
LTI law of eqn 4.20 predicts ``|e| <= 1e-7`` rad from the initial error, whichever is
later): the task-space position error RMS and max (micrometres), the orientation error RMS
(microradians), the normal-force error RMS and max (N), the tilt-moment error RMS (N m,
flat face only), the largest deviation of the motion error from the LTI law (rad, whole
run) and the wall time per simulated second. Step-cost timing is in ``bench_step.py``.

With ``--plant mujoco`` the runs are the ideal plant sampled at 1 kHz and the same
controller on MuJoCo (``ScenarioOptions(plant="mujoco")``: each example's tool and contact,
:class:`~motionforce.apps.examples.MujocoSettings`), and the table adds the mean
penetration (micrometres, ``-h``; 0 for the rigid plant) and the MuJoCo steps without
contact after the start (the README's MuJoCo table).

Run (the full paths take a few minutes on one core)::

    python benchmarks/bench_examples.py                  # 2 s of each example
    python benchmarks/bench_examples.py --full           # the whole paths
    python benchmarks/bench_examples.py --examples panda_polish_table --raster
    python benchmarks/bench_examples.py --full --plant mujoco
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from dataclasses import replace

from motionforce.apps import examples
from motionforce.apps.examples import Scenario, ScenarioOptions, ScenarioResult
from motionforce.errors import ContactWarning

RUNS: tuple[tuple[str, ScenarioOptions], ...] = (
    ("continuous", ScenarioOptions(mode="continuous")),
    ("sampled", ScenarioOptions(mode="sampled")),
    ("sampled+filter", ScenarioOptions(mode="sampled", wrench_filter=True)),
)
#: The runs of ``--plant mujoco``: the same sampled loop on both plants.
MUJOCO_RUNS: tuple[tuple[str, ScenarioOptions], ...] = (
    ("ideal sampled", ScenarioOptions(mode="sampled")),
    ("MuJoCo", ScenarioOptions(mode="sampled", plant="mujoco")),
)
#: The columns ``--plant mujoco`` adds.
CONTACT_HEADER = ("penetration um", "contact losses")

HEADER = (
    "example",
    "run",
    "pos RMS um",
    "pos max um",
    "ori RMS urad",
    "force RMS N",
    "force max N",
    "moment RMS N m",
    "|e-e_LTI| rad",
    "wall s / sim s",
)


def _g(x: float, scale: float = 1.0, spec: str = ".3g") -> str:
    return "n/a" if math.isnan(x) else format(x * scale, spec)


def row(label: str, run: str, result: ScenarioResult, contact: bool = False) -> list[str]:
    """One table row of a run's figures (``contact``: with :data:`CONTACT_HEADER`)."""
    f = result.figures
    simulated = float(result.metadata["t_final"])
    moment = _g(f.moment_rms) if result.scenario.constraint.dim > 1 else "-"
    extra = [_g(f.penetration_mean, 1e6), str(f.contact_loss_steps)] if contact else []
    return [
        label,
        run,
        _g(f.position_rms, 1e6),
        _g(f.position_max, 1e6),
        _g(f.orientation_rms, 1e6),
        _g(f.force_rms),
        _g(f.force_max),
        moment,
        _g(f.lti_deviation),
        f"{result.runtime / simulated:.2f}",
        *extra,
    ]


def table(rows: list[list[str]]) -> str:
    """Left-aligned columns."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join(
        "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument(
        "--t-final", type=float, default=2.0, metavar="S", help="simulated time (default 2 s)"
    )
    parser.add_argument("--full", action="store_true", help="simulate each whole path")
    parser.add_argument(
        "--examples",
        nargs="+",
        choices=sorted(examples.EXAMPLES),
        default=list(examples.EXAMPLES),
        metavar="NAME",
        help="which examples (default: all)",
    )
    parser.add_argument(
        "--raster",
        action="store_true",
        help="also run the flat face on its raster (a C1 path: see build_ur5_flat_face)",
    )
    parser.add_argument(
        "--initial-error",
        type=float,
        default=ScenarioOptions().initial_error,
        metavar="RAD",
        help="initial joint error on every q1 (default 1e-3 rad)",
    )
    parser.add_argument(
        "--plant",
        choices=("ideal", "mujoco"),
        default="ideal",
        help="mujoco: the ideal plant sampled and MuJoCo, with the contact columns",
    )
    args = parser.parse_args(argv)
    cases: list[tuple[str, Scenario]] = [
        (name, examples.EXAMPLES[name].build()) for name in args.examples
    ]
    if args.raster:
        cases.append(("ur5_flat_face (raster)", examples.build_ur5_flat_face(path="raster")))
    contact = args.plant == "mujoco"
    runs = MUJOCO_RUNS if contact else RUNS
    rows = [list(HEADER) + (list(CONTACT_HEADER) if contact else [])]
    for label, scenario in cases:
        t_final = None if args.full else min(args.t_final, scenario.reference.duration)
        for run, base in runs:
            opts = replace(base, t_final=t_final, initial_error=args.initial_error)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ContactWarning)  # counted in the table
                result = examples.run_scenario(scenario, opts)
            rows.append(row(label, run, result, contact))
        print(f"done: {label}", file=sys.stderr, flush=True)
    span = "whole paths" if args.full else f"first {args.t_final:g} s"
    plants = ", ideal and MuJoCo plants" if contact else ""
    print(f"task-space examples, {span}, initial error {args.initial_error:g} rad{plants}")
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())

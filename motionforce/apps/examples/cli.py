"""Command-line options of ``motionforce example NAME`` (:class:`ScenarioOptions`).

``--plant mujoco`` runs the example on MuJoCo, which runs the sampled loop only: without
``--mode`` it implies ``--mode sampled``; ``--plant mujoco --mode continuous`` is an error
(exit code 2, the message gives the fix).
"""

from __future__ import annotations

import argparse

from .measure import MODES, PLANTS, ScenarioOptions

__all__ = ["add_arguments", "options_from_args"]


# ---------------------------------------------------------------------- command-line options
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``motionforce example``: ``--plant``, ``--mode``,
    ``--t-final``, ``--out``, ``--no-plots``, ``--wrench-filter``, ``--initial-error``,
    ``--dt``, ``--control-period``, ``--substeps``."""
    d = ScenarioOptions()
    parser.add_argument(
        "--plant",
        choices=PLANTS,
        default=d.plant,
        help="ideal (the package's rigid frictionless contact, default) or mujoco (MuJoCo's "
        "compliant contact, sampled loop only; pip install 'motionforce[mujoco]')",
    )
    parser.add_argument(
        "--mode",
        choices=MODES,
        default=None,
        help="continuous (RK4, force loop exact) or sampled (controller at --control-period, "
        "wrench measured one period late, zero-order hold); default continuous on the ideal "
        "plant, sampled on mujoco (the only mode there)",
    )
    parser.add_argument(
        "--t-final",
        type=float,
        metavar="S",
        default=None,
        help="simulated time in s (default: the path's duration)",
    )
    parser.add_argument(
        "--out", metavar="DIR", default=None, help="write trajectory.csv, figures.json, PNGs here"
    )
    parser.add_argument("--no-plots", action="store_true", help="with --out: no PNG plots")
    parser.add_argument(
        "--wrench-filter",
        action="store_true",
        help="sampled mode: dead-beat low-pass on the measured wrench (alpha = 1/(1+K_F))",
    )
    parser.add_argument(
        "--initial-error",
        type=float,
        metavar="RAD",
        default=d.initial_error,
        help=f"initial joint error on every q1 coordinate (default {d.initial_error:g} rad)",
    )
    parser.add_argument(
        "--dt", type=float, metavar="S", default=d.dt, help=f"RK4 step (default {d.dt:g} s)"
    )
    parser.add_argument(
        "--control-period",
        type=float,
        metavar="S",
        default=d.control_period,
        help=f"controller period, sampled mode (default {d.control_period:g} s)",
    )
    parser.add_argument(
        "--substeps",
        type=int,
        default=d.substeps,
        help=f"ideal plant: RK4 steps per control period (default {d.substeps})",
    )


def options_from_args(args: argparse.Namespace) -> ScenarioOptions:
    """The :class:`ScenarioOptions` of parsed :func:`add_arguments` options.

    Without ``--mode`` the mode is ``sampled`` on MuJoCo and ``continuous`` otherwise.

    Raises:
        ScenarioError: ``--plant mujoco --mode continuous``, or a bad value.
    """
    plant = getattr(args, "plant", ScenarioOptions().plant)
    mode = args.mode
    if mode is None:
        mode = "sampled" if plant == "mujoco" else ScenarioOptions().mode
    return ScenarioOptions(
        plant=plant,
        mode=mode,
        t_final=args.t_final,
        dt=args.dt,
        control_period=args.control_period,
        substeps=args.substeps,
        wrench_filter=args.wrench_filter,
        initial_error=args.initial_error,
    )

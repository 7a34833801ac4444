"""Command-line options of ``motionforce example NAME`` (:class:`ScenarioOptions`)."""

from __future__ import annotations

import argparse

from .measure import MODES, ScenarioOptions

__all__ = ["add_arguments", "options_from_args"]


# ---------------------------------------------------------------------- command-line options
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``motionforce example``: ``--mode``, ``--t-final``, ``--out``,
    ``--no-plots``, ``--wrench-filter``, ``--initial-error``, ``--dt``,
    ``--control-period``, ``--substeps``."""
    d = ScenarioOptions()
    parser.add_argument(
        "--mode",
        choices=MODES,
        default=d.mode,
        help="continuous (RK4, force loop exact) or sampled (controller at --control-period, "
        "wrench measured one period late, zero-order hold)",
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
        help=f"plant RK4 steps per control period (default {d.substeps})",
    )


def options_from_args(args: argparse.Namespace) -> ScenarioOptions:
    """The :class:`ScenarioOptions` of parsed :func:`add_arguments` options."""
    return ScenarioOptions(
        mode=args.mode,
        t_final=args.t_final,
        dt=args.dt,
        control_period=args.control_period,
        substeps=args.substeps,
        wrench_filter=args.wrench_filter,
        initial_error=args.initial_error,
    )

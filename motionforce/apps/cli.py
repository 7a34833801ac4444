"""The ``motionforce`` command line (also ``python -m motionforce``).

Subcommands:

``inspect ROBOT``
    Load a URDF file or an example-robot-data robot and print its joints, frames, total
    mass and the dynamic terms ``D``, ``H`` and ``J_E`` at the reference configuration.

``paper --out DIR``
    The paper's Section 5 reproduction (:mod:`motionforce.apps.paper`): CSV, metrics, plots,
    ``replay.html`` and a summary table.

``example NAME``
    One of the worked examples (:mod:`motionforce.apps.examples`): a real arm following a path
    on a surface while pressing on it, with its tracking and force figures.

``sweep STUDY.toml --workers N [--scheduler ADDR] --out DIR``
    A robustness or tuning study (:mod:`motionforce.sweep`): one simulation per point of the
    study's parameter space, on a Dask cluster, into a resumable table and plots.

Adding a subcommand takes two small functions: ``_cmd_NAME(args) -> int`` doing the work
and ``_register_NAME(subparsers)`` declaring its arguments with
``parser.set_defaults(func=_cmd_NAME)``; then append ``_register_NAME`` to
:data:`_COMMANDS`. Errors the package raises on purpose (:class:`MotionForceError`) are
reported by :func:`main` as one ``error: ...`` line on stderr with exit code 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .._version import __version__
from ..errors import MotionForceError, RobotModelError
from ..robot import Robot
from ._common import table

__all__ = ["build_parser", "main"]

#: Exit code for errors reported by motionforce (same as argparse's usage errors).
EXIT_ERROR = 2

_Subparsers = Any  # argparse's private _SubParsersAction type
_Register = Callable[[_Subparsers], None]


# ---------------------------------------------------------------------- helpers
def _is_urdf_path(spec: str) -> bool:
    """``ROBOT`` names a URDF file if it is an existing path or ends with ``.urdf``."""
    return os.path.exists(spec) or spec.lower().endswith(".urdf")


def _parse_locks(items: Sequence[str] | None) -> dict[str, float] | list[str]:
    """``--lock`` values: all ``NAME`` (locked at q_ref) or all ``NAME=POSITION``."""
    if not items:
        return []
    with_value = [item for item in items if "=" in item]
    if not with_value:
        return list(items)
    if len(with_value) != len(items):
        raise RobotModelError(
            f"--lock {' '.join(items)}: give either only joint names (locked at the reference "
            "configuration) or only NAME=POSITION pairs, not a mix."
        )
    positions: dict[str, float] = {}
    for item in items:
        name, _, value = item.partition("=")
        try:
            positions[name.strip()] = float(value)
        except ValueError:
            raise RobotModelError(
                f"--lock {item!r}: the position after '=' must be a number (rad or m)."
            ) from None
    return positions


def _load_robot(args: argparse.Namespace) -> Robot:
    """Build the :class:`~motionforce.robot.Robot` described by ``inspect``'s arguments."""
    locks = _parse_locks(args.lock)
    gravity = None if args.gravity is None else tuple(args.gravity)
    if _is_urdf_path(args.robot):
        ee = args.ee
        if ee is None:  # like Robot.from_example: the last frame of the (unlocked) model
            probe = Robot.from_urdf(args.robot, "universe")
            ee = probe.model.frames[probe.model.nframes - 1].name
        return Robot.from_urdf(
            args.robot, ee, workspace=args.workspace, gravity=gravity, locked_joints=locks
        )
    return Robot.from_example(
        args.robot, args.ee, workspace=args.workspace, gravity=gravity, locked_joints=locks
    )


def _fmt_limit(x: float) -> str:
    if not np.isfinite(x) or abs(x) >= 1e10:  # Pinocchio stores "no limit" as +-max double
        return "-inf" if x < 0 else "inf"
    return f"{x:.4g}"


def _fmt_range(lo: np.ndarray, hi: np.ndarray) -> str:
    return ", ".join(f"[{_fmt_limit(a)}, {_fmt_limit(b)}]" for a, b in zip(lo, hi, strict=True))


def _fmt_values(values: np.ndarray) -> str:
    return ", ".join(_fmt_limit(x) for x in values)


def _joint_kind(shortname: str) -> str:
    """A readable kind for a Pinocchio joint type (``JointModelRZ`` -> ``revolute (RZ)``)."""
    short = shortname.removeprefix("JointModel")
    kinds = (
        ("RevoluteUnboundedUnaligned", "continuous"),
        ("RevoluteUnaligned", "revolute"),
        ("PrismaticUnaligned", "prismatic"),
        ("RUB", "continuous"),
        ("Spherical", "spherical"),
        ("Translation", "translation"),
        ("Helical", "helical"),
        ("Planar", "planar"),
        ("FreeFlyer", "free-flyer"),
        ("Mimic", "mimic"),
        ("R", "revolute"),
        ("P", "prismatic"),
    )
    for prefix, kind in kinds:
        if short.startswith(prefix):
            return f"{kind} ({short})"
    return short


def _matrix(label: str, value: np.ndarray) -> str:
    """``label = [[...], ...]`` with rows aligned, in the current numpy print options."""
    tiny = 0.5 * 10.0 ** -int(np.get_printoptions()["precision"])
    clean = np.where(np.abs(value) < tiny, 0.0, value)  # no "-0." for round-off
    prefix = f"{label} = "
    return prefix + np.array2string(clean, separator=", ", prefix=prefix)


# ---------------------------------------------------------------------- inspect
def inspect_report(robot: Robot) -> str:
    """The text printed by ``motionforce inspect`` for a :class:`~motionforce.robot.Robot`."""
    model: pin.Model = robot.model
    lines = [
        f"robot: {robot.name}",
        f"nq = {robot.nq}, nv = {robot.nv}",
        f"end-effector frame: {robot.ee_frame}",
        f"workspace: {' '.join(robot.workspace)} (k = {robot.workspace_dim})",
        f"gravity (m/s^2): {_fmt_values(robot.gravity)}",
        "total mass (kg): "
        + np.format_float_positional(pin.computeTotalMass(model), precision=4, trim="0"),
        "",
        f"joints ({model.njoints - 1}):",
    ]
    rows = [["name", "type", "position limits", "velocity limits", "effort limits"]]
    lower, upper = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    velocity, effort = np.asarray(model.velocityLimit), np.asarray(model.effortLimit)
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        iq, iv = (
            slice(joint.idx_q, joint.idx_q + joint.nq),
            slice(joint.idx_v, joint.idx_v + joint.nv),
        )
        rows.append(
            [
                str(model.names[jid]),
                _joint_kind(joint.shortname()),
                _fmt_range(lower[iq], upper[iq]) if joint.nq == joint.nv else "none (unbounded)",
                _fmt_values(velocity[iv]),
                _fmt_values(effort[iv]),
            ]
        )
    lines += table(rows)
    lines += ["", f"frames ({model.nframes}):"]
    lines += table([[str(f.name), str(f.type).rsplit(".", 1)[-1]] for f in model.frames])

    q_ref = robot.q_ref
    state = robot.state_at(q_ref)
    with np.printoptions(precision=4, suppress=True):
        lines += [
            "",
            "at the reference configuration, zero velocity:",
            _matrix("q_ref", q_ref),
            _matrix("D (kg m^2)", np.asarray(state.D)),
            _matrix("H (N m)", np.asarray(state.H)),
            _matrix("J_E", np.asarray(state.J_E)),
        ]
    return "\n".join(lines)


def _cmd_inspect(args: argparse.Namespace) -> int:
    print(inspect_report(_load_robot(args)))
    return 0


def _register_inspect(subparsers: _Subparsers) -> None:
    parser = subparsers.add_parser(
        "inspect",
        help="print a robot's joints, frames, mass and D, H, J_E at q_ref",
        description=(
            "Load a robot and print its joints (limits), frames, total mass, and the mass "
            "matrix D, the nonlinear torques H and the workspace Jacobian J_E at the "
            "reference configuration with zero velocity."
        ),
    )
    parser.add_argument(
        "robot",
        metavar="ROBOT",
        help="a URDF file (an existing path or a name ending in .urdf) or an "
        "example-robot-data name such as 'panda' or 'ur5'",
    )
    parser.add_argument(
        "--ee", metavar="FRAME", default=None, help="end-effector frame (default: last frame)"
    )
    parser.add_argument(
        "--workspace",
        metavar="AXES",
        default=None,
        help="workspace axes from x y z rx ry rz, e.g. 'xy' (default: the full 6-D pose)",
    )
    parser.add_argument(
        "--gravity",
        nargs=3,
        type=float,
        metavar=("GX", "GY", "GZ"),
        default=None,
        help="world gravity in m/s^2 (default: the model's, 0 0 -9.81)",
    )
    parser.add_argument(
        "--lock",
        nargs="+",
        metavar="JOINT",
        default=None,
        help="joints to lock: names (locked at q_ref) or NAME=POSITION pairs",
    )
    parser.set_defaults(func=_cmd_inspect)


# ---------------------------------------------------------------------- paper
def _cmd_paper(args: argparse.Namespace) -> int:
    from .paper import config_from_args, run_and_report

    run_and_report(
        config_from_args(args), args.out, plots=not args.no_plots, replay=not args.no_replay
    )
    return 0


def _register_paper(subparsers: _Subparsers) -> None:
    from .paper import add_arguments

    parser = subparsers.add_parser(
        "paper",
        help="reproduce the paper's Section 5 example (planar arm on a circle)",
        description=(
            "Simulate the paper's illustration example: a 2-link planar arm pressing on the "
            "circle x^2 + y^2 = l^2 while moving along it under the motion/force controller "
            "(eqn 4.24), compare the motion error with the LTI error law (eqn 4.20), run the "
            "decoupling, model-mismatch and moving-surface studies, write trajectory.csv, "
            "metrics.json and PNG plots to --out, and print a summary table."
        ),
    )
    add_arguments(parser)
    parser.set_defaults(func=_cmd_paper)


#: Subcommand registration functions, in the order ``--help`` lists them.
_COMMANDS: list[_Register] = [_register_inspect]
_COMMANDS.append(_register_paper)


# ---------------------------------------------------------------------- example
def _cmd_example(args: argparse.Namespace) -> int:
    from .examples import options_from_args, run_and_report

    run_and_report(args.name, options_from_args(args), args.out, plots=not args.no_plots)
    return 0


def _register_example(subparsers: _Subparsers) -> None:
    from .examples import EXAMPLES, add_arguments

    listing = "; ".join(f"{name}: {ex.summary}" for name, ex in EXAMPLES.items())
    parser = subparsers.add_parser(
        "example",
        help="run a task-space example (a path on a surface with a contact force)",
        description=(
            "Run one of the task-space examples of motionforce.apps.examples (the same task as "
            "examples/NAME.py): a path on a contact surface turned into a joint reference, "
            "the motion/force controller (eqn 4.24), continuous or sampled simulation. "
            "Prints the task-space position and orientation errors and the force error "
            "after the transient; with --out also writes trajectory.csv, figures.json and "
            f"PNG plots. Examples: {listing}."
        ),
    )
    parser.add_argument("name", metavar="NAME", choices=sorted(EXAMPLES), help="the example")
    add_arguments(parser)
    parser.set_defaults(func=_cmd_example)


_COMMANDS.append(_register_example)


def _register_sweep(subparsers: _Subparsers) -> None:
    # the study runner lives with its library (motionforce.sweep); importing its CLI loads
    # neither Dask nor pyarrow, which it imports only when a study runs
    from ..sweep.cli import add_subparser

    add_subparser(subparsers)


_COMMANDS.append(_register_sweep)


# ---------------------------------------------------------------------- entry point
def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="motionforce",
        description="Hybrid motion/force control of robot arms in stiff contact.",
    )
    parser.add_argument("--version", action="version", version=f"motionforce {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for register in _COMMANDS:
        register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code.

    ``MotionForceError`` is printed as a one-line ``error: ...`` on stderr (exit code 2);
    argparse usage errors also give 2, ``--help`` and ``--version`` give 0.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors: keep main() returning
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else EXIT_ERROR)
    try:
        return int(args.func(args))
    except MotionForceError as exc:
        message = " ".join(str(exc).split())
        print(f"error: {message}", file=sys.stderr)
        return EXIT_ERROR

"""Command-line options of ``motionforce paper``: one option per :class:`PaperConfig` field."""

from __future__ import annotations

import argparse
import dataclasses

from .build import MODES, PaperConfig

__all__ = ["add_arguments", "config_from_args"]


# ---------------------------------------------------------------------- command-line options
def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


#: PaperConfig fields and their command-line option (the rest use ``--field-name``).
_OPTION_NAMES = {
    "surface_motion_terms": "--no-16prime",
    "controller_m2_scale": "--m2-scale",
    "decoupling": "--no-decoupling",
    "mismatch": "--no-mismatch",
    "moving_study": "--no-moving-study",
    "sampled_kf_study": "--no-sampled-kf-study",
    "ee_frame": "--ee",
}

_HELP = {
    "urdf": "the plant's URDF (default: the packaged planar arm)",
    "ee_frame": "tip frame of the URDF (default: ee)",
    "length": "link length l = circle radius (m)",
    "m1": "point mass of link 1 (kg)",
    "m2": "point mass of link 2 (kg)",
    "gravity": "gravity g along -y (m/s^2)",
    "alpha": "force scale: omega_cD = alpha (l^2 + y^2) / l^3 [x, y] (N)",
    "y_amplitude": "y_PD = A l sin(w t): A (-)",
    "y_frequency": "y_PD = A l sin(w t): w (rad/s)",
    "branch": "q2 = branch * 2 pi / 3 (-1: the paper's)",
    "poles": "closed-loop error poles (1/s), 3 (PID) or 2 (PD)",
    "kf": "force feedback gain K_F",
    "surface_motion_terms": "drop the moving-surface terms of eqn 16'",
    "controller_m2_scale": "the controller's m2 is m2 * this (model mismatch)",
    "e0": "initial error e(0) = q1D(0) - q1(0) (rad)",
    "ed0": "initial error rate e'(0) (rad/s)",
    "t_final": "simulated time (s)",
    "dt": "RK4 step, continuous mode (s)",
    "mode": "continuous (RK4, force loop exact) or sampled (ZOH at --control-period)",
    "control_period": "controller period, sampled mode (s)",
    "substeps": "plant RK4 steps per control period, sampled mode",
    "baumgarte": "constraint stabilisation rate (1/s)",
    "progress": "show progress bars",
    "moving": "main run on the moving circle, centre (a sin(w t), 0)",
    "moving_amplitude": "moving circle: a (m)",
    "moving_frequency": "moving circle: w (rad/s)",
    "decoupling": "skip the decoupling study",
    "decoupling_alpha": "decoupling study: alpha of the second run (N)",
    "decoupling_kf": "decoupling study: K_F of the second run",
    "mismatch": "skip the model-mismatch study",
    "mismatch_kf": "mismatch study: K_F values",
    "mismatch_m2_scale": "mismatch study: controller m2 scale",
    "moving_study": "skip the moving-surface study (with/without eqn 16')",
    "sampled_kf_study": "skip the sampled-time K_F study",
    "sampled_kf": "sampled-time K_F study: K_F values",
    "sampled_t_final": "sampled-time K_F study: simulated time (s)",
    "steady_start": "start of the steady force-error window (s), clipped to t_final / 2",
    "jobs": "processes for the studies' sweeps (0: one per CPU core, 1: no subprocesses)",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare ``--out``, ``--no-plots`` and one option per :class:`PaperConfig` field."""
    defaults = PaperConfig()
    parser.add_argument(
        "--out",
        metavar="DIR",
        default="out/paper",
        help="output folder (created; default out/paper)",
    )
    parser.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    parser.add_argument(
        "--no-replay", action="store_true", help="do not write replay.html (meshcat animation)"
    )
    for f in dataclasses.fields(PaperConfig):
        name = f.name
        flag = _OPTION_NAMES.get(name, _flag(name))
        default = getattr(defaults, name)
        text = _HELP[name]
        if isinstance(default, bool):
            action = "store_false" if flag.startswith("--no-") else "store_true"
            parser.add_argument(flag, dest=name, action=action, default=default, help=text)
        elif isinstance(default, tuple):
            parser.add_argument(
                flag,
                dest=name,
                type=float,
                nargs="+",
                metavar="X",
                default=list(default),
                help=f"{text} (default: {' '.join(f'{x:g}' for x in default)})",
            )
        elif name == "mode":
            parser.add_argument(flag, dest=name, choices=MODES, default=default, help=text)
        elif name == "branch":
            parser.add_argument(
                flag, dest=name, type=int, choices=(-1, 1), default=default, help=text
            )
        elif isinstance(default, int):
            parser.add_argument(
                flag,
                dest=name,
                type=int,
                metavar="N",
                default=default,
                help=f"{text} (default: {default})",
            )
        elif isinstance(default, float):
            parser.add_argument(
                flag,
                dest=name,
                type=float,
                metavar="X",
                default=default,
                help=f"{text} (default: {default:g})",
            )
        else:
            metavar = "FRAME" if name == "ee_frame" else "PATH"
            parser.add_argument(flag, dest=name, metavar=metavar, default=default, help=text)


def config_from_args(args: argparse.Namespace) -> PaperConfig:
    """The :class:`PaperConfig` of parsed :func:`add_arguments` options.

    Raises:
        PaperConfigError: an out-of-range value.
    """
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(PaperConfig)}
    for name in ("poles", "mismatch_kf", "sampled_kf"):
        values[name] = tuple(values[name])
    return PaperConfig(**values)

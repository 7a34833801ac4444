"""The controller on MuJoCo next to the ideal plant: Panda and UR5 polishing a table.

Case (issue 12): a circle of radius 0.1 m at 0.2 m/s cruise (trapezoidal scaling) on a
horizontal table through the tool point of the robot's posture, pressing 10 N (ramped in
0.1 s), tool axis along the inward normal, triple pole at -20 1/s and ``K_F = 0.5``, the
controller at 1 kHz (1 ms) with the wrench measured at the sample instant. Runs:

* ``ideal``: the package's :class:`~motionforce.Simulator`, sampled at 1 kHz (4 RK4
  substeps), the rigid frictionless contact;
* ``mujoco``: :class:`~motionforce.plants.mujoco.MujocoPlant`, a 15 mm tool sphere,
  frictionless stiff contact (``solref 0.002 1``, ``solimp 0.99 0.999 0.001``), RK4 at 1 ms;
* ``mujoco mu=0.1``: sliding friction 0.1 with the settings the notes give for friction
  (``solimp 0.9 0.95 0.001``, ``solreffriction 0.1 1``). The controller has no answer to
  friction yet (it projects the measured tangential wrench out): the next issue's.

Figures after the force ramp (t >= 0.2 s): tangential path error RMS (the end-effector
origin's distance to the desired path, tangent-plane part, um), normal-force error RMS
(mN, along the normal: friction is tangential), mean penetration (um: ``-h``, the
tool's depth into the MuJoCo surface; 0 for the rigid plant), steps without contact
after the start, and the wall time per simulated second. The must-show bounds (issue
12) are 20 um, 10 mN and no lift-off, frictionless.

Run::

    python benchmarks/bench_mujoco.py             # 2 s of each run
    python benchmarks/bench_mujoco.py --full      # the whole circle (4.2 s)
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from dataclasses import dataclass

import numpy as np

from motionforce import (
    ConstraintForce,
    Gains,
    MotionForceController,
    Robot,
    SimulationLog,
    Simulator,
    TaskReference,
)
from motionforce.constraints import Plane
from motionforce.paths import circle_on_plane
from motionforce.timing import TrapezoidalScaling

#: Postures with the tool pointing down (rad); the Panda uses its SRDF reference posture.
UR5_POSTURE = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)
PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
RADIUS, SPEED, FORCE, RAMP, PERIOD, ACCEL_FRACTION = 0.1, 0.2, 10.0, 0.1, 1e-3, 0.25


@dataclass
class CircleCase:
    """One robot's polishing case: everything a plant needs to run it."""

    name: str
    robot: Robot
    plane: Plane
    reference: TaskReference
    force: ConstraintForce
    gains: Gains

    def controller(self) -> MotionForceController:
        """A fresh controller (its integrals are reset by every run anyway)."""
        return MotionForceController(
            self.robot,
            self.plane,
            self.reference,
            self.force,
            self.gains,
            control_period=PERIOD,
        )

    def start(self) -> tuple[np.ndarray, np.ndarray]:
        s = self.reference.sample(self.reference.t0)
        return np.asarray(s.q, dtype=float), np.asarray(s.v, dtype=float)

    @property
    def duration(self) -> float:
        return float(self.reference.duration)


def circle_case(name: str) -> CircleCase:
    """The case for ``"panda"`` or ``"ur5"`` (builds the reference: ~1 s of IK)."""
    if name == "panda":
        robot = Robot.from_example("panda", "panda_hand", locked_joints=list(PANDA_FINGERS))
        posture = robot.q_ref
    elif name == "ur5":
        robot = Robot.from_example("ur5", "tool0")
        posture = np.array(UR5_POSTURE)
    else:
        raise ValueError(f"robot must be 'panda' or 'ur5', got {name!r}")
    p = np.asarray(robot.state_at(posture).position, dtype=float)
    plane = Plane(point=p, normal=(0.0, 0.0, 1.0))
    path = circle_on_plane(p - np.array([RADIUS, 0.0, 0.0]), (0.0, 0.0, 1.0), RADIUS)
    length = 2.0 * math.pi * RADIUS
    scaling = TrapezoidalScaling(length / (SPEED * (1.0 - ACCEL_FRACTION)), ACCEL_FRACTION)
    ref = TaskReference(robot, plane, path, scaling, orientation="normal", posture=posture)
    return CircleCase(
        name,
        robot,
        plane,
        ref,
        ConstraintForce(FORCE, ramp_time=RAMP),
        Gains.from_poles([-20.0] * 3, kf=0.5),
    )


@dataclass(frozen=True)
class Figures:
    tangential_rms: float  # m
    force_rms: float  # N
    penetration: float  # m
    losses: int
    wall_per_second: float  # s of wall time per simulated s


def figures(case: CircleCase, log: SimulationLog, wall: float, after: float = 0.2) -> Figures:
    """The figures of one run (see the module docstring), window ``t >= after``."""
    n = case.plane.normal
    w = log.t >= after - 1e-12
    p_des = np.array([case.reference.desired_position(float(t)) for t in log.t[w]])
    err = log.position[w] - p_des
    tangential = err - np.outer(err @ n, n)
    normal_error = (log.wrench_desired - log.wrench)[w][:, :3] @ n  # friction is tangential
    losses = int(getattr(log, "contact_loss_steps", 0))
    span = float(log.t[-1] - log.t[0])
    return Figures(
        tangential_rms=float(np.sqrt(np.mean(np.sum(tangential**2, axis=1)))),
        force_rms=float(np.sqrt(np.mean(normal_error**2))),
        penetration=float(np.mean(-log.h[w, 0])),
        losses=losses,
        wall_per_second=wall / span,
    )


def run_ideal(case: CircleCase, t_final: float) -> Figures:
    q0, v0 = case.start()
    sim = Simulator(case.controller(), mode="sampled", control_period=PERIOD, substeps=4)
    start = time.perf_counter()
    log = sim.run(q0, v0, case.reference.t0 + t_final, t0=case.reference.t0)
    return figures(case, log, time.perf_counter() - start)


def run_mujoco(case: CircleCase, t_final: float, friction: float = 0.0) -> Figures:
    from motionforce.plants import ContactSettings, ToolSphere
    from motionforce.plants.mujoco import MujocoPlant

    if friction > 0.0:
        contact = ContactSettings(
            friction=friction, solimp=(0.9, 0.95, 0.001, 0.5, 2.0), solreffriction=(0.1, 1.0)
        )
    else:
        contact = ContactSettings()
    plant = MujocoPlant(case.robot, case.plane, ToolSphere(0.015), contact=contact)
    q0, v0 = case.start()
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # contact losses are counted in the table
        log = plant.run(
            case.controller(),
            case.reference.t0 + t_final,
            control_period=PERIOD,
            q0=q0,
            v0=v0,
            t0=case.reference.t0,
        )
    return figures(case, log, time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--full", action="store_true", help="the whole circle (4.2 s)")
    parser.add_argument("--robots", nargs="+", default=["panda", "ur5"])
    parser.add_argument("--t-final", type=float, default=2.0, help="simulated s (not --full)")
    args = parser.parse_args(argv)
    print(
        "| robot | plant | tangential RMS (um) | normal-force RMS (mN) | penetration (um) "
        "| contact-loss steps | wall s / sim s |\n|---|---|---|---|---|---|---|"
    )
    ok = True
    for name in args.robots:
        case = circle_case(name)
        t_final = case.duration if args.full else min(args.t_final, case.duration)
        runs = (
            ("ideal (Simulator, 1 kHz)", lambda c=case, t=t_final: run_ideal(c, t)),
            ("MuJoCo, frictionless", lambda c=case, t=t_final: run_mujoco(c, t)),
            ("MuJoCo, mu = 0.1", lambda c=case, t=t_final: run_mujoco(c, t, 0.1)),
        )
        for label, run in runs:
            f = run()
            print(
                f"| {name} | {label} | {f.tangential_rms * 1e6:.3g} | {f.force_rms * 1e3:.3g} "
                f"| {f.penetration * 1e6:.3g} | {f.losses} | {f.wall_per_second:.2g} |"
            )
            if label == "MuJoCo, frictionless":
                ok &= f.tangential_rms <= 20e-6 and f.force_rms <= 10e-3 and f.losses == 0
    print(
        f"\nmust-show (frictionless: <= 20 um, <= 10 mN, no lift-off): {'met' if ok else 'NOT met'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

"""Cost of the plant's contact models, measured in one run.

Prints a table: the wall time per plant evaluation (terms + solve, one RK4 stage of
``PinocchioPlant``) for the rigid frictionless contact, rigid with friction, compliant, and
compliant with friction, on the 2-DOF planar arm and the Panda pressing on a plane, and each
one's ratio to the rigid frictionless case; compiled (``PinocchioPlant(compiled=True)``, the
default: ``motionforce/_ext/plant.hpp``) and the Python steps (``compiled=False``).

Run: ``python benchmarks/bench_contacts.py``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from motionforce import Robot, planar_arm_urdf
from motionforce.constraints import Plane
from motionforce.contact_models import CompliantContact, Friction, RigidContact
from motionforce.plants.pinocchio import PinocchioPlant

CASES = {
    "rigid": {"contact": RigidContact()},
    "rigid + friction": {"contact": RigidContact(), "friction": Friction(0.2, viscous=1.0)},
    "compliant": {"contact": CompliantContact(1e5, 300.0)},
    "compliant + friction": {
        "contact": CompliantContact(1e5, 300.0),
        "friction": Friction(0.2, viscous=1.0),
    },
}


def _robots() -> dict[str, tuple[Robot, np.ndarray]]:
    planar = Robot.from_urdf(planar_arm_urdf(2), "ee", workspace="xy", gravity=(0, -9.81, 0))
    panda = Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )
    return {"planar 2-DOF": (planar, np.array([0.6, -1.6])), "Panda": (panda, panda.q_ref)}


def _per_eval(
    robot: Robot, q: np.ndarray, kwargs: dict[str, object], n: int, compiled: bool
) -> float:
    up = np.array([0.0, 1.0, 0.0]) if robot.workspace == ("x", "y") else np.array([0.0, 0.0, 1.0])
    plane = Plane(robot.state_at(q).position - 1e-5 * up, up)  # the tool 10 um above it
    plant = PinocchioPlant(
        robot,
        plane,
        step=1e-4,
        contact_check="ignore",
        compiled=compiled,
        **kwargs,  # type: ignore[arg-type]
    )
    v = np.full(robot.nv, 0.01)
    best = np.inf
    for _ in range(5):
        plant.reset(q, v)
        start = time.perf_counter()
        plant.advance(np.zeros(robot.nv), n * 1e-4)
        best = min(best, (time.perf_counter() - start) / (4 * n))
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200, help="RK4 steps per timing")
    args = parser.parse_args(argv)
    print(f"{'robot':<14}{'contact':<24}{'compiled':>12}{'ratio':>8}{'Python':>12}{'ratio':>8}")
    for name, (robot, q) in _robots().items():
        base: dict[bool, float] = {}
        for case, kwargs in CASES.items():
            row = f"{name:<14}{case:<24}"
            for compiled in (True, False):
                t = _per_eval(robot, q, kwargs, args.steps, compiled)
                b = base.setdefault(compiled, t)
                row += f"{t * 1e6:>9.1f} us{t / b:>8.2f}"
            print(row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

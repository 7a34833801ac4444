"""A compiled control step next to the Pinocchio floor and to motionforce's Python step.

Prototype for issue 5's step-speed target (``compute()`` within 3x of the floor). The
extension ``cstep`` (``cstep.cpp``, built by ``build.sh``) evaluates eqn 4.24 for the Panda
with its hand on a plane (m = 1), a joint reference and a constant normal force. This script

1. checks its torque against :class:`motionforce.MotionForceController` on random states
   (same partition, same integral, same measured wrench), and
2. prints microseconds per call of: the floor (the 7 Pinocchio calls, from Python), the
   compiled step, and motionforce's ``evaluate`` for the same problem, measured in one run.

Run: ``bash benchmarks/compiled_step/build.sh``, then
``python benchmarks/compiled_step/bench_compiled_step.py``.
"""

from __future__ import annotations

import sys
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

import motionforce as mf
from motionforce.constraints import Plane

HERE = Path(__file__).resolve().parent
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _best(fn: Callable[[], object], number: int = 20000, repeat: int = 7) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def main() -> int:
    sys.path.insert(0, str(HERE))
    try:
        import cstep  # type: ignore[import-not-found]
    except ImportError as exc:
        print(f"cstep is not built ({exc}); run: bash {HERE / 'build.sh'}")
        return 1
    robot = mf.Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )
    model, nv = robot.model, robot.nv
    rng = np.random.default_rng(0)
    normal = np.array([0.1, -0.2, 1.0])
    p0 = robot.state_at(robot.q_ref).position.copy()
    force, kp, kd, ki, kf = 10.0, 100.0, 20.0, 5.0, 0.7
    q_ref = robot.q_ref
    q = pin.integrate(model, q_ref, 0.05 * rng.standard_normal(nv))
    v = rng.standard_normal(nv)
    qD = pin.integrate(model, q, 0.05 * rng.standard_normal(nv))
    vD, aD = rng.standard_normal(nv), rng.standard_normal(nv)
    w = rng.standard_normal(6)

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return qD, vD, aD

    plane = Plane(p0, normal)
    ctrl = mf.MotionForceController(
        robot,
        plane,
        mf.JointFunction(reference, nv),
        mf.ConstraintForce(force),
        mf.Gains(kp, kd, ki, kf),
    )
    step = cstep.PlaneStep(
        model, robot.ee_frame, normal, p0, force, *(np.full(nv - 1, g) for g in (kp, kd, ki)), kf
    )
    worst = 0.0
    for i in range(200):
        if i:
            q = pin.integrate(model, q_ref, 0.3 * rng.standard_normal(nv))
            v = rng.standard_normal(nv)
            w = rng.standard_normal(6)
        Z = rng.standard_normal(nv)
        out = ctrl.evaluate(0.0, q, v, Z)
        ind = list(out.manifold.partition.independent) if out.manifold else []
        tau_py = out.torque(w)
        tau_c = step.step(q, v, qD, vD, aD, Z[ind], w)
        worst = max(worst, float(np.max(np.abs(tau_c - tau_py))))
    print(f"|tau_compiled - tau_motionforce| over 200 random states: max {worst:.2e} N m")
    if step.dependent() != ctrl.manifold.partition.dependent[0]:  # type: ignore[union-attr]
        print("the two implementations chose different dependent joints")
        return 1

    data = model.createData()
    fid, zeros, z = robot.ee_frame_id, np.zeros(nv), np.zeros(nv - 1)
    buf = np.zeros(nv)

    def floor() -> None:
        pin.crba(model, data, q)
        pin.nonLinearEffects(model, data, q, v)
        pin.forwardKinematics(model, data, q, v, zeros)
        pin.computeJointJacobians(model, data)
        pin.updateFramePlacement(model, data, fid)
        pin.getFrameJacobian(model, data, fid, LWA)
        pin.getFrameClassicalAcceleration(model, data, fid, LWA)

    rows = {
        "Pinocchio floor (7 calls from Python)": _best(floor),
        "compiled step (cstep.step_into)": _best(
            lambda: step.step_into(q, v, qD, vD, aD, z, w, buf)
        ),
        "motionforce evaluate() + torque()": _best(
            lambda: ctrl.evaluate(0.0, q, v, np.zeros(nv)).torque(w), number=2000
        ),
    }
    base = rows["Pinocchio floor (7 calls from Python)"]
    print(f"{'Panda on a plane':<40}{'us / call':>11}{'x floor':>9}")
    for name, us in rows.items():
        print(f"{name:<40}{us:>11.2f}{us / base:>9.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The paper's Section 5 example: a 2-link planar arm pressing on a circle while moving on it.

The loop a user writes: load the robot, describe the surface, the path, the force and the
gains, build the controller (eqn 4.24), simulate it on a stiff-contact plant, then print
and plot the result (on a real arm, ``tau = ctrl.compute(t, q, v, wrench)`` once per
period, with the measured wrench ON the surface, is the whole loop). The tip
stays inside the circle ``x^2 + y^2 = 1`` on the branch ``q2 = -2 pi / 3``, moves as
``y_D = 0.5 sin t`` (eqns 5.6-5.8, 5.7-5.8 corrected, ``docs/method.md``) and presses
outward with ``omega_cD = 5 (1 + y^2) [x, y]`` N at the ACTUAL tip position. It starts
with ``e(0) = -0.1`` rad; with an exact model the error must follow the LTI law
``e'' + 15 e' + 75 e + 125 int e = 0`` (eqn 4.20) and the force error must vanish.
``motionforce paper`` runs the same task with its studies and files
(:mod:`motionforce.apps.paper`); ``tests/test_examples.py`` checks both give the same run.

Run::

    python examples/paper_planar_arm.py
    python examples/paper_planar_arm.py --t-final 2 --no-show
"""

import argparse
import math
from importlib.resources import files

import numpy as np

import motionforce as mf
from motionforce import analysis
from motionforce.constraints import Circle

parser = argparse.ArgumentParser(description="The paper's planar arm on a circle.")
parser.add_argument("--t-final", type=float, default=10.0, help="simulated time, s")
parser.add_argument("--no-show", action="store_true", help="do not open the plot window")
args = parser.parse_args()

# 1. The robot: Craig's arm (l = 1 m, point masses 1 kg), gravity along -y.
urdf = (files("motionforce") / "data" / "planar_2dof.urdf").read_text(encoding="utf-8")
robot = mf.Robot.from_urdf(urdf, "ee", workspace="xy", gravity=(0, -9.81, 0))
# 2. The surface: the circle x^2 + y^2 = 1, the arm inside pressing out.
circle = Circle(radius=1.0, side="inside")


# 3. The path, as the joint reference q1D(t) of eqns 5.6-5.8; q2 is dependent (on the circle).
def q_desired(t: float) -> tuple:
    s = 0.5 * math.sin(t)
    q1 = math.pi / 3 + math.asin(s)
    q1d = 0.5 * math.cos(t) / math.cos(q1 - math.pi / 3)
    q1dd = (-s + math.sin(q1 - math.pi / 3) * q1d**2) / math.cos(q1 - math.pi / 3)
    return np.array([q1, -2 * math.pi / 3]), np.array([q1d, 0.0]), np.array([q1dd, 0.0])


# 4. The force ON the surface, a function of the actual pose; gains: triple pole at -5 1/s.
def omega_desired(M: object, t: float) -> np.ndarray:
    x, y = M.translation[0], M.translation[1]  # type: ignore[attr-defined]
    return 5.0 * (1 + y * y) * np.array([x, y])


force = mf.WrenchFunction(omega_desired)
gains = mf.Gains.from_poles([-5.0] * 3, kf=0.5)  # K_D = 15, K_P = 75, K_I = 125

# 5. The controller, with q2 = joint2 the dependent coordinate.
ctrl = mf.MotionForceController(
    robot,
    circle,
    mf.JointFunction(q_desired, robot.nq),
    force,
    gains,
    partition=["joint2"],
    manifold_options={"auto_repartition": False},
)

# 6. Start on the circle with e(0) = q1D(0) - q1(0) = -0.1 rad and e'(0) = 0 (q2 solved on
#    the circle), and simulate: RK4 at 1 ms, the force loop solved exactly (continuous time).
qD, vD, _ = q_desired(0.0)
q0 = ctrl.manifold.solve([qD[0] + 0.1, qD[1]], 0.0)
q0, v0 = ctrl.manifold.project(q0, 0.0, [vD[0], 0.0])
log = mf.Simulator(ctrl, dt=1e-3).run(q0, v0, t_final=args.t_final)

# 7. The motion error against the LTI law, the force error and the constraint residual.
x, y = log.position[:, 0], log.position[:, 1]
wd = 5.0 * (1 + y * y)[:, None] * np.column_stack([x, y])
print(f"simulated {log.t[-1]:g} s, {log.t.size} samples")
print(f"max |e - e_LTI| (eqn 4.20): {analysis.lti_deviation(log, gains):.3g} rad")
print(f"max force error: {analysis.force_error(log, desired=wd).max:.3g} N")
print(f"max |h|: {np.max(np.abs(log.h)):.3g} m^2")
print(f"e at the end: {log.e[-1, 0]:.9g} rad")
print(f"contact force at the end: {np.linalg.norm(log.wrench[-1]):.9g} N")

if not args.no_show:
    import matplotlib.pyplot as plt

    e_lti = analysis.lti_solutions(log, gains)[0].e
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, layout="constrained")
    top.plot(log.t, log.e[:, 0], label="e")
    top.plot(log.t, e_lti, "--", label="e_LTI (eqn 4.20)")
    top.set_ylabel("rad")
    top.legend()
    bottom.plot(log.t, log.wrench, label=["f_x", "f_y"])
    bottom.set(xlabel="t (s)", ylabel="N")
    bottom.legend()
    plt.show()

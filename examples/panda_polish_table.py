"""The Panda polishing a table: a circle of radius 0.1 m at 0.2 m/s, pressing with 10 N.

The loop a user writes: load the robot, describe the surface, the path, the force and the
gains, build the controller (eqn 4.24), simulate it on a stiff-contact plant, then print
and plot the errors. ``motionforce example panda_polish_table`` runs the same task with the
shared runner (:mod:`motionforce.apps.examples`, which also writes files);
``tests/test_examples.py`` checks that both give the same figures.

Run::

    python examples/panda_polish_table.py
    python examples/panda_polish_table.py --mode sampled --t-final 2 --no-show
"""

import argparse
import math

import numpy as np

import motionforce as mf
from motionforce import analysis
from motionforce.constraints import Plane
from motionforce.paths import circle_on_plane
from motionforce.timing import TrapezoidalScaling

parser = argparse.ArgumentParser(description="The Panda polishing a table, 10 N.")
parser.add_argument(
    "--mode",
    choices=("continuous", "sampled"),
    default="continuous",
    help="continuous (RK4, force loop exact) or sampled (controller at 1 kHz)",
)
parser.add_argument(
    "--t-final", type=float, default=None, help="simulated time, s (default: the path)"
)
parser.add_argument("--no-show", action="store_true", help="do not open the plot window")
args = parser.parse_args()

# 1. The robot: the Panda with its fingers locked (7 joints); the end-effector is the hand.
robot = mf.Robot.from_example(
    "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
)
# 2. The surface: a table (normal +z) through the hand's position at the reference posture.
p0 = robot.state_at(robot.q_ref).position.copy()
table = Plane(point=p0, normal=(0.0, 0.0, 1.0))
# 3. The path: a circle of radius 0.1 m starting at the hand, at 0.2 m/s cruise speed
#    (trapezoidal profile accelerating for 25% of the time: length = 0.75 T speed), with the
#    hand's z axis along the table's inward normal. TaskReference solves the inverse
#    kinematics on the surface once, here, and rejects a path out of reach.
radius, speed = 0.1, 0.2
path = circle_on_plane(p0 - np.array([radius, 0.0, 0.0]), (0.0, 0.0, 1.0), radius)
scaling = TrapezoidalScaling(2 * math.pi * radius / (0.75 * speed), 0.25)
reference = mf.TaskReference(robot, table, path, scaling, orientation="normal")
# 4. The force: press 10 N along the normal, ramped up in 0.1 s. The gains: the motion error
#    obeys e'' + K_D e' + K_P e + K_I int e = 0 (eqn 4.20) with a triple pole at -20 1/s.
force = mf.ConstraintForce(10.0, ramp_time=0.1)
gains = mf.Gains.from_poles([-20.0] * 3, kf=0.5)

# 5. The controller. On a real cell: tau = ctrl.compute(t, q, v, wrench) once per period.
sampled = args.mode == "sampled"
ctrl = mf.MotionForceController.for_task(
    reference, force, gains, control_period=1e-3 if sampled else None
)  # the robot and the surface are the reference's

# 6. Simulate from the reference's start, projected onto the surface (run()'s default).
t0 = reference.t0
t_final = t0 + (reference.duration if args.t_final is None else args.t_final)
sim = mf.Simulator(ctrl, mode=args.mode, dt=1e-3, control_period=1e-3)
log = sim.run(t_final=t_final, t0=t0)

# 7. The errors after the force ramp: end-effector position and contact force.
after = t0 + 0.1
p_desired = np.array([reference.desired_position(t) for t in log.t])
position = analysis.position_error(log, p_desired, t_from=after)
force_err = analysis.force_error(log, t_from=after, part="force")
print(f"simulated {log.t[-1] - t0:g} s ({args.mode}), {position.samples} samples after the ramp")
print(f"position error: RMS {position.rms:.6g} m, max {position.max:.6g} m")
print(f"force error: RMS {force_err.rms:.6g} N, max {force_err.max:.6g} N")
print(f"pressing force at the end: {-log.wrench[-1, 2]:.9g} N")

if not args.no_show:
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, layout="constrained")
    top.semilogy(log.t, np.maximum(analysis.position_error_series(log, p_desired), 1e-12))
    top.set_ylabel("|p - p_D| (m)")
    bottom.plot(log.t, -log.wrench[:, 2], label="pressing force -f_z")
    bottom.set(xlabel="t (s)", ylabel="N")
    bottom.legend()
    plt.show()

"""The Panda polishing a plane that oscillates 2 cm at 0.5 Hz along its normal, 10 N.

The loop a user writes: load the robot, describe the surface, the path, the force and the
gains, build the controller (eqn 4.24), simulate it on a stiff-contact plant, then print
and plot the errors. The surface moves (eqn 3.1'): the controller adds the moving-surface
terms of eqn 16', so the motion error still follows the LTI law of eqn 4.20. The circle is
given in the plane's own frame, so in the world the hand rides up and down with it.
``motionforce example panda_moving_plane`` runs the same task with the shared runner;
``tests/test_examples.py`` checks that both give the same figures.

Run::

    python examples/panda_moving_plane.py
    python examples/panda_moving_plane.py --mode sampled --t-final 2 --no-show
"""

import argparse
import math

import numpy as np

import motionforce as mf
from motionforce import analysis
from motionforce.constraints import Moving, Oscillation, Plane
from motionforce.paths import circle_on_plane
from motionforce.timing import TrapezoidalScaling

parser = argparse.ArgumentParser(description="The Panda on an oscillating plane, 10 N.")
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
# 2. The surface: the plane (normal +z) through the hand at the reference posture, moving
#    as 0.02 sin(2 pi 0.5 t) m along z.
p0 = robot.state_at(robot.q_ref).position.copy()
motion = Oscillation((0.0, 0.0, 1.0), 0.02, 2 * math.pi * 0.5)
surface = Moving(Plane(point=p0, normal=(0.0, 0.0, 1.0)), motion)
# 3. The path: a circle of radius 0.1 m in the plane's frame at 0.2 m/s cruise speed.
radius, speed = 0.1, 0.2
path = circle_on_plane(p0 - np.array([radius, 0.0, 0.0]), (0.0, 0.0, 1.0), radius)
scaling = TrapezoidalScaling(2 * math.pi * radius / (0.75 * speed), 0.25)
reference = mf.TaskReference(robot, surface, path, scaling, orientation="normal")
# 4. The force: 10 N along the normal, ramped up in 0.1 s; gains: triple pole at -20 1/s.
force = mf.ConstraintForce(10.0, ramp_time=0.1)
gains = mf.Gains.from_poles([-20.0] * 3, kf=0.5)

# 5. The controller. On a real cell: tau = ctrl.compute(t, q, v, wrench) once per period.
sampled = args.mode == "sampled"
ctrl = mf.MotionForceController.for_task(
    reference, force, gains, control_period=1e-3 if sampled else None
)  # the robot and the surface are the reference's

# 6. Simulate from the reference's start, projected onto the surface (run()'s default). On
#    a moving surface the reference ends with the path, so the run stops at the last whole
#    1 ms step inside it.
t0 = reference.t0
span = min(reference.duration, reference.duration if args.t_final is None else args.t_final)
t_final = t0 + 1e-3 * math.floor(span / 1e-3 + 1e-9)
log = mf.Simulator(ctrl, mode=args.mode, dt=1e-3, control_period=1e-3).run(t_final=t_final, t0=t0)

# 7. The errors after the force ramp (p_D moves with the plane), and the pressing force.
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
    top.plot(log.t, log.position[:, 2], label="hand z")
    top.plot(log.t, p_desired[:, 2], "--", label="p_D z (rides with the plane)")
    top.set_ylabel("m")
    top.legend()
    bottom.plot(log.t, -log.wrench[:, 2], label="pressing force -f_z")
    bottom.set(xlabel="t (s)", ylabel="N")
    bottom.legend()
    plt.show()

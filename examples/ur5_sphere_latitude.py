"""The UR5 tracing a latitude circle on a ball of radius 0.3 m while pressing 15 N on it.

The loop a user writes: load the robot, describe the surface, the path, the force and the
gains, build the controller (eqn 4.24), simulate it on a stiff-contact plant, then print
and plot the errors. The ball is placed so that the latitude circle 30 degrees from its top
starts at the tool of a comfortable elbow-up posture (the UR5's own reference, all zeros,
is the stretched-arm singularity); ``tool0``'s z axis points at the centre all along.
``motionforce example ur5_sphere_latitude`` runs the same task with the shared runner;
``tests/test_examples.py`` checks that both give the same figures.

Run::

    python examples/ur5_sphere_latitude.py
    python examples/ur5_sphere_latitude.py --mode sampled --t-final 2 --no-show
"""

import argparse
import math

import numpy as np

import motionforce as mf
from motionforce import analysis
from motionforce.constraints import Sphere
from motionforce.paths import latitude_circle
from motionforce.timing import TrapezoidalScaling

parser = argparse.ArgumentParser(description="The UR5 on a ball, 15 N.")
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

# 1. The robot, and a posture with the elbow up and the tool pointing down (rad).
robot = mf.Robot.from_example("ur5", "tool0")
posture = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]
p0 = robot.state_at(np.array(posture)).position.copy()
# 2. The surface: a ball of radius 0.3 m, the tool outside it, with the point 30 degrees
#    from its top (on its +y side) at the tool.
radius, polar = 0.3, math.pi / 6
centre = p0 - radius * np.array([0.0, math.sin(polar), math.cos(polar)])
ball = Sphere(centre, radius, side="outside")
# 3. The path: that latitude circle (radius 0.15 m) at 0.2 m/s cruise speed (trapezoidal
#    profile accelerating for 25% of the time), tool axis along the inward normal; the
#    inverse kinematics keeps the joints near the posture.
path = latitude_circle(centre.tolist(), radius, polar, start_angle=math.pi / 2)
length = 2 * math.pi * radius * math.sin(polar)
scaling = TrapezoidalScaling(length / (0.75 * 0.2), 0.25)
reference = mf.TaskReference(robot, ball, path, scaling, orientation="normal", posture=posture)
# 4. The force: 15 N into the ball, ramped up in 0.1 s; gains: triple pole at -20 1/s.
force = mf.ConstraintForce(15.0, ramp_time=0.1)
gains = mf.Gains.from_poles([-20.0] * 3, kf=0.5)

# 5. The controller. On a real cell: tau = ctrl.compute(t, q, v, wrench) once per period.
sampled = args.mode == "sampled"
ctrl = mf.MotionForceController.for_task(
    reference, force, gains, control_period=1e-3 if sampled else None
)  # the robot and the surface are the reference's

# 6. Simulate from the reference's start, projected onto the surface (run()'s default).
t0 = reference.t0
t_final = t0 + (reference.duration if args.t_final is None else args.t_final)
log = mf.Simulator(ctrl, mode=args.mode, dt=1e-3, control_period=1e-3).run(t_final=t_final, t0=t0)

# 7. The errors after the force ramp, and the pressing force along the ball's normal.
after = t0 + 0.1
p_desired = np.array([reference.desired_position(t) for t in log.t])
position = analysis.position_error(log, p_desired, t_from=after)
force_err = analysis.force_error(log, t_from=after, part="force")
normal = (log.position[-1] - centre) / radius
print(f"simulated {log.t[-1] - t0:g} s ({args.mode}), {position.samples} samples after the ramp")
print(f"position error: RMS {position.rms:.6g} m, max {position.max:.6g} m")
print(f"force error: RMS {force_err.rms:.6g} N, max {force_err.max:.6g} N")
print(f"pressing force at the end: {-normal @ log.wrench[-1, :3]:.9g} N")

if not args.no_show:
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, layout="constrained")
    top.semilogy(log.t, np.maximum(analysis.position_error_series(log, p_desired), 1e-12))
    top.set_ylabel("|p - p_D| (m)")
    bottom.plot(log.t, np.linalg.norm(log.wrench[:, :3], axis=1), label="|f| on the ball")
    bottom.set(xlabel="t (s)", ylabel="N")
    bottom.legend()
    plt.show()

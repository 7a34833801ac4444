"""The UR5 wiping a table with a flat tool face: 15 N and zero tilt moments (m = 3).

The loop a user writes: load the robot, describe the surface, the path, the force and the
gains, build the controller (eqn 4.24), simulate it on a stiff-contact plant, then print
and plot the errors. ``FlatFaceOnPlane`` keeps the face on the table (the normal distance)
and flat (two tilts of ``tool0``'s z axis), so the arm keeps ``l = 3`` free coordinates:
the two in-plane translations and the spin. The path is a smooth figure eight, 0.2 m wide.
``motionforce example ur5_flat_face`` runs the same task with the shared runner (also on a
raster, ``build_ur5_flat_face(path="raster")``); ``tests/test_examples.py`` checks that
both give the same figures.

Run::

    python examples/ur5_flat_face.py
    python examples/ur5_flat_face.py --mode sampled --t-final 2 --no-show
"""

import argparse
import math

import numpy as np

import motionforce as mf
from motionforce import analysis
from motionforce.constraints import FlatFaceOnPlane
from motionforce.paths import Path
from motionforce.timing import QuinticScaling

parser = argparse.ArgumentParser(description="The UR5 with a flat tool face, 15 N.")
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
# 2. The surface: the table (normal +z) through the tool, the tool's z axis held along -z.
face = FlatFaceOnPlane(point=p0, normal=(0.0, 0.0, 1.0), tool_axis=(0.0, 0.0, 1.0))


# 3. The path: a figure eight (lemniscate of Gerono) through the tool, 0.2 m along x and
#    0.1 m along y, in 6 s with a quintic time scaling (smooth: a C2 reference).
def figure_eight(s: float) -> np.ndarray:
    a = 2 * math.pi * s
    return p0 + 0.1 * np.array([math.sin(a), 0.5 * math.sin(2 * a), 0.0])


path = Path(figure_eight, name="figure eight 0.2 m")
reference = mf.TaskReference(
    robot, face, path, QuinticScaling(6.0), orientation="normal", posture=posture
)
# 4. The wrench, one entry per constraint row: 15 N into the table and zero moments about
#    the tilt axes (the face presses evenly); gains: triple pole at -20 1/s.
force = mf.ConstraintForce([15.0, 0.0, 0.0], ramp_time=0.1)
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

# 7. The errors after the force ramp: position, force and the tilt moments.
after = t0 + 0.1
p_desired = np.array([reference.desired_position(t) for t in log.t])
position = analysis.position_error(log, p_desired, t_from=after)
force_err = analysis.force_error(log, t_from=after, part="force")
moment_err = analysis.force_error(log, t_from=after, part="moment")
print(f"simulated {log.t[-1] - t0:g} s ({args.mode}), {position.samples} samples after the ramp")
print(f"position error: RMS {position.rms:.6g} m, max {position.max:.6g} m")
print(f"force error: RMS {force_err.rms:.6g} N, max {force_err.max:.6g} N")
print(f"moment error: RMS {moment_err.rms:.6g} N m, max {moment_err.max:.6g} N m")
print(f"pressing force at the end: {-log.wrench[-1, 2]:.9g} N")

if not args.no_show:
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, layout="constrained")
    top.plot(log.position[:, 0], log.position[:, 1], label="tool")
    top.plot(p_desired[:, 0], p_desired[:, 1], "--", label="p_D")
    top.set(xlabel="x (m)", ylabel="y (m)", aspect="equal")
    top.legend()
    bottom.plot(log.t, log.wrench[:, 3:], label=["mx", "my", "mz"])
    bottom.set(xlabel="t (s)", ylabel="moment on the table (N m)")
    bottom.legend()
    plt.show()

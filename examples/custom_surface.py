"""Your own surface on your own robot: a sine-wave floor under a 6-joint URDF arm, 10 N.

The loop a user writes: load the robot, describe the surface, the path, the force and the
gains, build the controller (eqn 4.24), simulate it on a stiff-contact plant, then print
and plot the errors. The robot is a URDF file (``motionforce/data/spatial_6dof.urdf``: a
base yaw, two pitches and a roll-pitch-roll wrist); the surface is the floor
``z = z0 + a sin(k x)`` written as a ``FunctionConstraint``::

    h(p)  = p_z - z0 - a sin(k p_x)           (m, positive above the floor)
    G     = [-a k cos(k x), 0, 1, 0, 0, 0]    (along the twist [pdot; omega])
    drift = a k^2 sin(k x) pdot_x^2           (d^2 h / ds^2 along the twist)

with those analytic derivatives, or with ``--numerical`` FunctionConstraint's own finite
differences. ``motionforce example custom_surface`` runs the same task with the shared
runner; ``tests/test_examples.py`` checks that both give the same figures.

Run::

    python examples/custom_surface.py
    python examples/custom_surface.py --numerical --mode sampled --no-show
"""

import argparse
import math
from importlib.resources import files

import numpy as np
import pinocchio as pin

import motionforce as mf
from motionforce import analysis
from motionforce.constraints import FunctionConstraint
from motionforce.paths import Path
from motionforce.timing import QuinticScaling

parser = argparse.ArgumentParser(description="A sine-wave floor under a 6-joint arm, 10 N.")
parser.add_argument(
    "--mode",
    choices=("continuous", "sampled"),
    default="continuous",
    help="continuous (RK4, force loop exact) or sampled (controller at 1 kHz)",
)
parser.add_argument(
    "--t-final", type=float, default=None, help="simulated time, s (default: the path)"
)
parser.add_argument("--numerical", action="store_true", help="numerical derivatives of h")
parser.add_argument("--no-show", action="store_true", help="do not open the plot window")
args = parser.parse_args()

# 1. The robot from its URDF text, and a posture with the tool pointing down (rad).
urdf = (files("motionforce") / "data" / "spatial_6dof.urdf").read_text(encoding="utf-8")
robot = mf.Robot.from_urdf(urdf, "tool")
posture = [0.0, 0.3, 1.6, 0.0, math.pi - 1.9, 0.0]
p0 = robot.state_at(np.array(posture)).position.copy()
# 2. The surface: z = z0 + a sin(k x) through the tool, a = 2 cm, k = 15 rad/m.
a, k = 0.02, 15.0
z0 = float(p0[2] - a * math.sin(k * p0[0]))


def h(M: pin.SE3, t: float) -> np.ndarray:  # the value, from the end-effector pose M
    return np.array([M.translation[2] - z0 - a * math.sin(k * M.translation[0])])


def jacobian(M: pin.SE3, t: float) -> np.ndarray:  # dh along the twist [pdot; omega]
    return np.array([[-a * k * math.cos(k * M.translation[0]), 0, 1, 0, 0, 0]], dtype=float)


def drift(M: pin.SE3, t: float, twist: np.ndarray) -> np.ndarray:  # d^2 h / ds^2
    return np.array([a * k * k * math.sin(k * M.translation[0]) * twist[0] ** 2])


derivatives = {} if args.numerical else {"jacobian": jacobian, "drift": drift}
floor = FunctionConstraint(h, 1, stationary=True, name="sine_floor", **derivatives)
# 3. The path: a circle of radius 8 cm in x-y lifted onto the floor, starting at the tool,
#    in 4 s (quintic scaling), the tool axis along the floor's normal (it tilts up to 17 deg).
r, cx, cy = 0.08, float(p0[0] - 0.08), float(p0[1])


def lifted_circle(s: float) -> np.ndarray:
    x, y = cx + r * math.cos(2 * math.pi * s), cy + r * math.sin(2 * math.pi * s)
    return np.array([x, y, z0 + a * math.sin(k * x)])


path = Path(lifted_circle, name="circle on the sine floor")
reference = mf.TaskReference(
    robot, floor, path, QuinticScaling(4.0), orientation="normal", posture=posture
)
# 4. The force: 10 N along the normal, ramped up in 0.1 s; gains: triple pole at -20 1/s.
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
log = mf.Simulator(ctrl, mode=args.mode, dt=1e-3, control_period=1e-3).run(t_final=t_final, t0=t0)

# 7. The errors after the force ramp.
after = t0 + 0.1
p_desired = np.array([reference.desired_position(t) for t in log.t])
position = analysis.position_error(log, p_desired, t_from=after)
force_err = analysis.force_error(log, t_from=after, part="force")
kind = "numerical" if args.numerical else "analytic"
print(
    f"simulated {log.t[-1] - t0:g} s ({args.mode}, {kind} derivatives), "
    f"{position.samples} samples after the ramp"
)
print(f"position error: RMS {position.rms:.6g} m, max {position.max:.6g} m")
print(f"force error: RMS {force_err.rms:.6g} N, max {force_err.max:.6g} N")
print(f"contact force at the end: {np.linalg.norm(log.wrench[-1, :3]):.9g} N")

if not args.no_show:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(layout="constrained")
    ax.semilogy(log.t, np.maximum(analysis.position_error_series(log, p_desired), 1e-12))
    ax.set(xlabel="t (s)", ylabel="|p - p_D| (m)", title=floor.name)
    plt.show()

"""Calibrating the force/torque sensor on the Panda's flange, then reading omega_c with it.

The loop a user writes: move the arm to 6 static poses, read the sensor at each (averaged
over a dwell), identify its bias and the tool's mass and centre of mass by least squares,
then turn the readings of a contact into omega_c (the wrench the tool exerts on the surface,
at the end-effector, world axes) for the controller. The sensor is simulated here
(:class:`motionforce.sensor.SensorSimulator`): on a real cell, replace ``sim.read`` by the
sensor driver's reading.

Run::

    python examples/sensor_calibration.py
    python examples/sensor_calibration.py --mode single --no-show   # no averaging
"""

import argparse
import math

import numpy as np

import motionforce as mf
from motionforce.sensor import ForceTorqueSensor, SensorSimulator, Tool, calibrate

parser = argparse.ArgumentParser(description="Calibrate a force/torque sensor on the Panda.")
parser.add_argument(
    "--mode",
    choices=("averaged", "single"),
    default="averaged",
    help="the reading at each pose: the mean over the dwell, or a single sample",
)
parser.add_argument(
    "--t-final", type=float, default=0.6, help="simulated calibration time, s (6 equal dwells)"
)
parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
parser.add_argument("--no-show", action="store_true", help="do not open the plot window")
args = parser.parse_args()

# 1. The robot: the Panda, fingers locked; the contact point is the hand's tool centre point.
robot = mf.Robot.from_example(
    "panda", "panda_hand_tcp", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
)
# 2. The hardware (unknown to the user): a sensor on the flange carrying a 1.2 kg tool, with
#    a bias; sampled at 1 kHz, one sample of delay, noise 0.05 N and 0.0025 N m per sample.
true_tool = Tool(mass=1.2, com=(0.003, -0.002, 0.045))
true_bias = np.array([2.0, -1.5, 3.0, 0.05, -0.08, 0.02])
hardware = ForceTorqueSensor(robot, "panda_link8", tool=true_tool, bias=true_bias)
sim = SensorSimulator(hardware, rate=1000.0, delay=1, noise=(0.05, 0.0025), seed=args.seed)
# 3. What the user knows: the frame the sensor is bolted to and its sign (+1: it reads the
#    wrench the tool exerts on it). The tool and the bias are what the calibration finds.
sensor = ForceTorqueSensor(robot, "panda_link8", sign=+1)
# 4. Six static poses that put gravity along +z, +x, -y, -x, +y, -z of the sensor frame:
#    tilting the flange about two different axes makes every parameter visible.
poses = []
for changes in ({}, {5: 0.0, 6: 0.0}, {5: 0.0, 6: math.pi / 2}, {5: math.pi, 6: 0.0},
                {5: math.pi, 6: math.pi / 2}, {1: -0.79, 3: -0.73, 5: 3.08}):  # fmt: skip
    q = robot.q_ref
    for i, value in changes.items():
        q[i] = value
    poses.append(q)
# 5. At each pose (the arm still, no contact), read the sensor at 1 kHz for the dwell and
#    drop its first 10 ms: the delayed output still holds the previous pose's reading.
T, dwell = 1e-3, max(11, round(args.t_final / 6 / 1e-3))
readings, t = [], 0.0
for q in poses:
    samples = []
    for _ in range(dwell):
        samples.append(sim.read(t, q, None))  # the driver's reading on a real cell
        t += T
    readings.append(np.mean(samples[10:], axis=0) if args.mode == "averaged" else samples[-1])
cal = calibrate(sensor, poses, readings)
# 6. The identified parameters against the truth.
bias_err = cal.bias - true_bias
print(f"{len(poses)} poses, {dwell} samples each ({args.mode}); condition numbers "
      f"{cal.condition_force:.3g} (force), {cal.condition_torque:.3g} (torque)")  # fmt: skip
print(f"residual RMS: {cal.residual_force:.3g} N, {cal.residual_torque:.3g} N m")
print(f"tool mass: {cal.tool.mass:.6f} kg (true {true_tool.mass} kg)")
print(f"tool centre of mass: {np.round(cal.tool.com * 1e3, 3).tolist()} mm "
      f"(true {np.round(true_tool.com * 1e3, 3).tolist()} mm)")  # fmt: skip
print(f"bias: {np.round(cal.bias, 4).tolist()} (true {true_bias.tolist()})")
mass_err = abs(cal.tool.mass - true_tool.mass) / true_tool.mass * 100
print(f"mass error: {mass_err:.4g} %")
print(f"centre of mass error: {np.linalg.norm(cal.tool.com - true_tool.com) * 1e3:.4g} mm")
print(f"force bias error: {np.abs(bias_err[:3]).max():.4g} N")
print(f"torque bias error: {np.abs(bias_err[3:]).max():.4g} N m")
# 7. Use it: the hand presses a table with 10 N (omega_c, the wrench ON the table). Each
#    period: read the sensor, compensate with the calibrated model, give omega_c to the
#    controller (ctrl.compute(t, q, v, w[robot.workspace_rows])).
q = robot.q_ref
omega_c = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
pose = cal.sensor.pose(q)  # once per period, from q (or an updated RobotState)
raw, seen = [], []
for _ in range(200):
    r = sim.read(t, q, omega_c)
    raw.append(r)
    seen.append(cal.sensor.wrench(pose, r))
    t += T
seen = np.array(seen)  # its first sample is the delayed one of the last calibration pose
mean = seen[10:].mean(axis=0)
print(f"pressing force read: {-mean[2]:.4f} N (true 10 N), raw f_z {raw[-1][2]:.4g} N")
print(f"omega_c error of the mean: {np.abs(mean - omega_c)[:3].max():.4g} N")
# 8. A sensor rewired with the opposite sign after the calibration: compensated, it reads
#    -omega_c + 2 X^-1 G. With this heavy tool that is a press even in free space, where
#    omega_c must be zero: the check that catches it before the contact.
flipped = SensorSimulator(hardware, flip_sign=True)
free = cal.sensor.wrench(pose, flipped.read(0.0, q, None))
press = cal.sensor.wrench(pose, flipped.read(T, q, omega_c))
print(f"flipped sign: normal force {-free[2]:.4g} N in free space, {-press[2]:.4g} N pressing")

if not args.no_show:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(layout="constrained")
    for j, axis in enumerate("xyz"):
        ax.bar(np.arange(6) + 0.25 * (j - 1), np.array(readings)[:, j], 0.25, label=f"f_{axis}")
    ax.set(xlabel="pose", ylabel="N", title="the readings that calibrate (sensor axes)")
    ax.legend()
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, layout="constrained")
    top.plot(np.array(raw)[:, 2], label="raw reading f_z (sensor axes)")
    top.set_ylabel("N")
    top.legend()
    bottom.plot(-seen[:, 2], label="compensated pressing force -omega_c,z")
    bottom.axhline(10.0, color="k", lw=0.5)
    bottom.set(xlabel="sample (1 kHz)", ylabel="N")
    bottom.legend()
    plt.show()

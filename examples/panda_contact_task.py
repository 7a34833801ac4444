"""The whole contact task on the Panda: approach, touch, press 10 N, polish, lift off, retract.

The loop a user writes around a :class:`motionforce.task.ContactTask`: the path on the table
(a circle), the force, the gains, the phases' settings; then one ``task.compute(t, q, v,
wrench)`` per control period against a plant (here :func:`motionforce.task.run_task` does
that loop), the phase changes printed as they happened, and a replay page with the phase
shown in it.

The plant: MuJoCo (``--plant mujoco``, ``solref 0.02``: a soft contact, 0.01-0.1 mm
deep at 10 N) or the package's own plant with a compliant contact (``--plant pinocchio``,
k = 1e5 N/m; it needs ``motionforce.plants.pinocchio``).

Run::

    python examples/panda_contact_task.py
    python examples/panda_contact_task.py --no-show --quick
    python examples/panda_contact_task.py --replay out/contact_task.html
"""

import argparse
import math

import numpy as np

import motionforce as mf
from motionforce.constraints import Plane
from motionforce.paths import circle_on_plane
from motionforce.task import Approach, ContactTask, GuardedApproach, Phase, Retract, run_task
from motionforce.timing import TrapezoidalScaling

parser = argparse.ArgumentParser(description="The Panda: approach, press, polish, retract.")
parser.add_argument("--plant", choices=("mujoco", "pinocchio"), default="mujoco")
parser.add_argument("--speed", type=float, default=0.02, help="guarded speed, m/s")
parser.add_argument("--quick", action="store_true", help="short heights and path (for tests)")
parser.add_argument("--mode", choices=("sampled",), default="sampled", help="a 1 kHz loop only")
parser.add_argument("--t-final", type=float, default=None, help="s (default: the whole task)")
parser.add_argument("--replay", default=None, help="write the replay HTML page here")
parser.add_argument("--no-show", action="store_true", help="do not open the plot window")
parser.add_argument("--figures", default=None, help="save the two figures (PNG) in this folder")
args = parser.parse_args()

# 1. The robot and the table through the hand at the reference posture (normal +z).
robot = mf.Robot.from_example(
    "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
)
p0 = robot.state_at(robot.q_ref).position.copy()
table = Plane(point=p0, normal=(0.0, 0.0, 1.0))
# 2. The path on the table: a circle (the task plays it after the press phase).
radius, duration = (0.02, 0.3) if args.quick else (0.05, 1.0)
circle = circle_on_plane(p0 - np.array([radius, 0.0, 0.0]), (0.0, 0.0, 1.0), radius)
path = mf.TaskReference(robot, table, circle, TrapezoidalScaling(duration, 0.25))
# 3. The task: 10 N, approach to 5 cm above the circle's start, guarded approach at 2 cm/s
#    until 1 N is measured, force ramp, the circle, lift-off, retract 5 cm.
height = 0.005 if args.quick else 0.05
task = ContactTask(
    path,
    10.0,
    mf.Gains.from_poles([-20.0] * 3, kf=0.5),
    approach=Approach(height=height, duration=0.2),
    guarded=GuardedApproach(speed=args.speed, contact_force=1.0),
    retract=Retract(height=height, duration=0.5),
)
print(task.describe())

# 4. The plant.
if args.plant == "mujoco":
    from motionforce.plants import ContactSettings
    from motionforce.plants.mujoco import MujocoPlant

    plant = MujocoPlant(robot, table, contact=ContactSettings(solref=(0.02, 1.0)))
else:
    from motionforce.contact_models import CompliantContact
    from motionforce.plants.pinocchio import PinocchioPlant

    plant = PinocchioPlant(robot, table, contact=CompliantContact(1e5, 2 * math.sqrt(2e5)),
                           contact_check="ignore")  # fmt: skip

# 5. The loop (run_task): q, v = plant.state(); w = plant.contact_wrench();
#    tau = task.compute(t, q, v, w); plant.advance(tau, 1e-3). Start above the circle.
t_final = args.t_final or 0.2 + height / args.speed + 0.4 + duration + 0.2 + 0.6
log = run_task(task, plant, t_final, 1e-3, q0=task.approach_configuration)
for event in task.events:
    print(event)

# 6. The figures: the peak force at the touch, the force 0.3 s after it, on the path.
touch = log.event(Phase.PRESS)
i = int(np.searchsorted(log.t, touch.t + 0.3 - 1e-9)) if touch else -1
on_path = log.mask(Phase.PATH)
print(f"peak normal force: {np.max(log.normal_force):.4g} N")
print(f"normal force 0.3 s after the touch: {log.normal_force[i]:.6g} N")
print(f"normal force on the path: max error {np.max(np.abs(log.normal_force[on_path] - 10)):.3g} N")
print(f"final phase: {task.phase}")

if args.replay:
    from motionforce.viz import write_replay_html

    out = write_replay_html(robot, table, log, args.replay, geometry="collision",
                            captions=log.captions())  # fmt: skip
    print(f"replay written to {out}")

if args.figures or not args.no_show:
    import matplotlib

    if args.figures:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig1, top = plt.subplots(layout="constrained")
    top.plot(log.t, log.position[:, 2] - p0[2])
    top.set(xlabel="t (s)", ylabel="height above the table (m)")
    fig2, bottom = plt.subplots(layout="constrained")
    bottom.plot(log.t, log.normal_force, label="normal force")
    bottom.plot(log.t, log.force_desired, "--", label="desired")
    for phase, t_start, _ in log.spans():
        for ax in (top, bottom):
            ax.axvline(t_start, color="0.8", lw=0.8)
        bottom.text(t_start, 1.0, str(phase), rotation=90, fontsize=7, va="bottom")
    bottom.set(xlabel="t (s)", ylabel="N")
    bottom.legend()
    if args.figures:
        folder = __import__("pathlib").Path(args.figures)
        folder.mkdir(parents=True, exist_ok=True)
        fig1.savefig(folder / "panda_contact_task-height.png", dpi=80)
        fig2.savefig(folder / "panda_contact_task-forces.png", dpi=80)
    if not args.no_show:
        plt.show()

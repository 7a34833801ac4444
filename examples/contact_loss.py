"""Contact loss: the table disappears in the middle of the path; the task detects and reacts.

The Panda presses 10 N along a line on a table (MuJoCo plant). Half-way along the path
the table is removed (``plant.remove_surface()``). The supervision
(:mod:`motionforce.supervision`) sees the normal force stay below 1 N for 3 samples and
reacts as chosen: ``--reaction retract`` (default: move 3 cm away along the normal),
``hold`` (hold the pose in free space) or ``raise`` (a ContactLossError). A warning is
issued and the event is on ``task.events``: the task is never silent.

Run::

    python examples/contact_loss.py
    python examples/contact_loss.py --reaction hold --no-show
"""

import argparse
import warnings

import numpy as np

import motionforce as mf
from motionforce.constraints import Plane
from motionforce.errors import ContactLossError, SupervisionWarning
from motionforce.paths import Path
from motionforce.plants import ContactSettings
from motionforce.plants.mujoco import MujocoPlant
from motionforce.supervision import Supervision
from motionforce.task import Approach, ContactTask, GuardedApproach, run_task

parser = argparse.ArgumentParser(description="The table removed mid-path: detect and react.")
parser.add_argument("--reaction", choices=("retract", "hold", "raise"), default="retract")
parser.add_argument("--mode", choices=("sampled",), default="sampled", help="a 1 kHz loop only")
parser.add_argument("--t-final", type=float, default=None, help="s (default: 0.6 s after removal)")
parser.add_argument("--no-show", action="store_true", help="do not open the plot window")
parser.add_argument("--figures", default=None, help="save the two figures (PNG) in this folder")
args = parser.parse_args()

robot = mf.Robot.from_example(
    "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
)
p0 = robot.state_at(robot.q_ref).position.copy()
table = Plane(point=p0, normal=(0.0, 0.0, 1.0))
a, b = p0, p0 + np.array([0.05, 0.0, 0.0])
path = mf.TaskReference(robot, table, Path(lambda s: a + s * (b - a)), 0.5)
task = ContactTask(
    path,
    10.0,
    mf.Gains.from_poles([-20.0] * 3, kf=0.5),
    approach=Approach(height=0.005, duration=0.05),
    guarded=GuardedApproach(speed=0.02),
    supervision=Supervision(loss_force=1.0, loss_samples=3, reaction=args.reaction),
)
plant = MujocoPlant(robot, table, contact=ContactSettings(solref=(0.02, 1.0)))

t_remove = 0.05 + 0.3 + 0.3 + 0.25  # approach, guarded, press, half the path
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always", SupervisionWarning)
    try:
        log = run_task(task, plant, args.t_final or t_remove + 0.6, q0=task.approach_configuration,
                       remove_surface_at=t_remove)  # fmt: skip
    except ContactLossError as err:
        print(f"raised: {err}")
        raise SystemExit(0) from None
for w in caught:
    print(f"warning: {w.category.__name__}: {w.message}")
for event in task.events:
    print(event)

det = task.detections[0]
i = int(np.searchsorted(log.t, det.t - 1e-9))
z = log.position[:, 2]
after = log.t >= det.t
print(f"table removed at t = {log.surface_removed_at:.4f} s, detected at t = {det.t:.4f} s "
      f"({(det.t - log.surface_removed_at) * 1e3:.3g} ms later)")  # fmt: skip
print(f"travel after the detection: {(z[i] - z[after].min()) * 1e3:.3g} mm")
saturated_ms = np.count_nonzero(log.saturated[after].any(axis=1))  # 1 row per ms
print(f"torques saturated after the detection: {saturated_ms} ms")
print(f"final phase: {task.phase}")

if args.figures or not args.no_show:
    import matplotlib

    if args.figures:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig1, top = plt.subplots(layout="constrained")
    top.plot(log.t, z - p0[2])
    top.axvline(det.t, color="r", lw=0.8, label="detected")
    top.set(xlabel="t (s)", ylabel="height above the table (m)")
    top.legend()
    fig2, bottom = plt.subplots(layout="constrained")
    bottom.plot(log.t, log.normal_force_measured, label="measured normal force")
    bottom.axvline(log.surface_removed_at, color="0.5", lw=0.8, label="table removed")
    bottom.set(xlabel="t (s)", ylabel="N")
    bottom.legend()
    if args.figures:
        import pathlib

        folder = pathlib.Path(args.figures)
        folder.mkdir(parents=True, exist_ok=True)
        fig1.savefig(folder / "contact_loss-height.png", dpi=80)
        fig2.savefig(folder / "contact_loss-forces.png", dpi=80)
    if not args.no_show:
        plt.show()

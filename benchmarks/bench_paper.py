"""Wall time of the paper's Section 5 reproduction on this machine.

Prints a table: the default 10 s run (continuous RK4, dt = 1 ms, 40 000 controller
evaluations), compiled (one C++ call per RK4 step, ``Simulator(compiled=True)``) and on the
Python path (``compiled=False``), its cost per simulated second and per RK4 stage; the
Simulator's wall time per RK4 stage for the Panda on a sphere (a sinusoidal joint
reference, ``ConstraintForce(10)``), compiled and Python, against the Pinocchio floor
measured in the same run (bench_step.py's ``_floor``: crba, nonLinearEffects, forward
kinematics, the joint Jacobians, the frame placement, Jacobian and classical drift, called
from Python); and the time of the whole
``motionforce paper`` job with its studies (decoupling, model mismatch, sampled-time K_F,
moving surface: sweeps of :mod:`motionforce.apps.paper.studies`), run serially and on a
process pool of one worker per core.

Run: ``python benchmarks/bench_paper.py [--skip-full]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

import motionforce as mf
from motionforce.apps import paper

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_step import _floor
from bench_step import _time as _cpu_time


def _time(fn: object, *args: object) -> float:
    start = time.perf_counter()
    fn(*args)  # type: ignore[operator]
    return time.perf_counter() - start


def _paper_python(config: paper.PaperConfig) -> None:
    """The main run on the Python path (``Simulator(compiled=False)``)."""
    plant, model = paper.build_robots(config)
    ctrl = paper.make_controller(config, model)
    q0, v0 = paper.initial_state(config, ctrl)
    sim = mf.Simulator(ctrl, plant=plant, dt=config.dt, baumgarte=config.baumgarte, compiled=False)
    sim.run(q0, v0, config.t_final)


def _panda_sphere(compiled: bool, t_final: float) -> tuple[float, float]:
    """Wall time per RK4 stage (us) of the Panda on a sphere, and the floor (us)."""
    robot = mf.Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )
    qc = robot.q_ref
    radius = 0.3
    sphere = mf.constraints.Sphere(robot.state_at(qc).position - [0.0, 0.0, radius], radius)
    rng = np.random.default_rng(1)
    w, ph = rng.uniform(1.0, 2.0, 7), rng.uniform(0.0, 2 * np.pi, 7)

    def fn(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s_, c_ = np.sin(w * t + ph), np.cos(w * t + ph)
        return qc + 0.05 * s_, 0.05 * w * c_, -0.05 * w * w * s_

    ref = mf.JointFunction(fn, 7)
    s0 = ref.sample(0.0)
    q0, v0 = mf.ConstraintManifold(robot, sphere).project(s0.q, 0.0, s0.v)
    gains = mf.Gains.from_poles([[-4 - i, -5 - 0.5 * i, -7 + 0.2 * i] for i in range(6)], kf=0.5)
    ctrl = mf.MotionForceController(robot, sphere, ref, mf.ConstraintForce(10.0), gains)
    sim = mf.Simulator(ctrl, dt=1e-3, compiled=compiled)
    sim.run(q0, v0, 0.01)  # warm-up
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        sim.run(q0, v0, t_final)
        best = min(best, time.perf_counter() - start)
    stages = 4 * round(t_final / 1e-3)
    floor = _cpu_time(_floor(robot, q0, v0), 5, 2000)
    return best / stages * 1e6, floor


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-full", action="store_true", help="time only the main run")
    args = parser.parse_args(argv)
    config = paper.PaperConfig()
    paper.simulate(paper.PaperConfig(t_final=0.05))  # warm-up (imports, caches)
    main_run = _time(paper.simulate, config)
    stages = 4 * round(config.t_final / config.dt)
    py_run = _time(_paper_python, config)
    rows = [
        ("default 10 s run (continuous RK4, dt = 1 ms), compiled", f"{main_run:.2f} s"),
        ("  per simulated second", f"{main_run / config.t_final:.3f} s"),
        ("  per RK4 stage (controller + plant)", f"{main_run / stages * 1e6:.1f} us"),
        ("default 10 s run, Python path (compiled=False)", f"{py_run:.2f} s"),
        ("  per RK4 stage (controller + plant)", f"{py_run / stages * 1e6:.0f} us"),
    ]
    for compiled in (True, False):
        per_stage, floor = _panda_sphere(compiled, 1.0)
        label = "compiled" if compiled else "Python path"
        rows.append((f"Panda on a sphere, per RK4 stage, {label}", f"{per_stage:.1f} us"))
        rows.append(
            (f"  ratio to the Pinocchio floor ({floor:.2f} us)", f"{per_stage / floor:.1f}x")
        )
    if not args.skip_full:
        for jobs in (1, 0):
            cfg = paper.PaperConfig(jobs=jobs)
            label = "1 process" if jobs == 1 else f"{os.cpu_count()} processes"
            rows.append(
                (f"whole job with studies, {label}", f"{_time(paper.run_paper, cfg):.1f} s")
            )
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value:>10}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

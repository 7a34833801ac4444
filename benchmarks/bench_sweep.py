"""A 200-run sweep serially and on a Dask LocalCluster of 2 worker processes.

    python benchmarks/bench_sweep.py [--runs-per-kf 40] [--t-final 0.5] [--workers 2]

The study: the paper's planar arm on its circle (builder ``planar_circle``), ``K_F`` on a
grid of 5 values times a Latin-hypercube sample of the controller's mass error
``model_m2_scale`` in [0.8, 1.2] with a seeded initial-error perturbation; metrics: force
error, tracking error, LTI deviation. Prints the serial time, the cluster's start-up time,
the sweep's time on the started cluster, the speedup, and whether the two tables are equal
bit for bit (all columns but the wall times). Both sweeps run in this one process run, no
cache. The 1-minute load average is printed too: on a shared machine the ratio is only
meaningful when the load is below the number of cores.
"""

from __future__ import annotations

import argparse
import importlib
import os
import time

from motionforce.sweep import ParameterSpace, Range, Study, dask_client, run_study


def study(runs_per_kf: int, t_final: float) -> Study:
    space = ParameterSpace(
        grid={"kf": [0.0, 0.5, 1.0, 2.0, 4.0]},
        sample={"model_m2_scale": Range(0.8, 1.2)},
        n=runs_per_kf,
        method="lhs",
        fixed={"t_final": t_final, "dt": 5e-3, "e0_spread": 0.02},
        seed=2024,
    )
    return Study(
        "bench_sweep", "planar_circle", space, ["force_error", "tracking_error", "lti_deviation"]
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs-per-kf", type=int, default=40, help="LHS points per K_F (5 K_F)")
    ap.add_argument("--t-final", type=float, default=0.5, help="simulated time per run, s")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    s = study(args.runs_per_kf, args.t_final)
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    serial = run_study(s, progress=True)
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    with dask_client(args.workers) as client:
        client.wait_for_workers(args.workers)
        client.run(importlib.import_module, "motionforce.sweep")  # workers import once
        t_start = time.perf_counter() - t0
        t0 = time.perf_counter()
        dask = run_study(s, client, progress=True)
        t_dask = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    same = dask.table.without() == serial.table.without()
    mean_run = sum(r["wall_time_s"] for r in serial.table) / len(serial.table)
    mean_worker = sum(r["wall_time_s"] for r in dask.table) / len(dask.table)
    print(
        f"\n{len(s)} runs, {args.t_final} s simulated each; mean run {mean_run * 1e3:.0f} ms "
        f"serially, {mean_worker * 1e3:.0f} ms on a worker (equal on an idle machine)"
    )
    print(f"{'serial (this process)':<34} {t_serial:8.2f} s")
    print(f"{'LocalCluster start + imports':<34} {t_start:8.2f} s")
    print(f"{f'LocalCluster, {args.workers} worker processes':<34} {t_dask:8.2f} s")
    print(f"{'speedup (started cluster)':<34} {t_serial / t_dask:8.2f} x")
    print(f"{'speedup (including start-up)':<34} {t_serial / (t_dask + t_start):8.2f} x")
    print(f"{'tables equal bit for bit':<34} {same!s:>8}")
    print(f"{'failed runs':<34} {serial.failed:8d}")
    cores = os.cpu_count()
    print(f"load average (1 min) before / after: {load0:.2f} / {load1:.2f} on {cores} cores")


if __name__ == "__main__":
    main()

"""Wall time of the paper's Section 5 reproduction on this machine.

Prints a table: the default 10 s run (continuous RK4, dt = 1 ms, 40 000 controller
evaluations), its cost per simulated second and per RK4 stage, and the time of the whole
``motionforce paper`` job with its studies (decoupling, model mismatch, sampled-time K_F,
moving surface: sweeps of :mod:`motionforce.apps.paper.studies`), run serially and on a
process pool of one worker per core.

Run: ``python benchmarks/bench_paper.py [--skip-full]``.
"""

from __future__ import annotations

import argparse
import os
import time

from motionforce.apps import paper


def _time(fn: object, *args: object) -> float:
    start = time.perf_counter()
    fn(*args)  # type: ignore[operator]
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-full", action="store_true", help="time only the main run")
    args = parser.parse_args(argv)
    config = paper.PaperConfig()
    paper.simulate(paper.PaperConfig(t_final=0.05))  # warm-up (imports, caches)
    main_run = _time(paper.simulate, config)
    stages = 4 * round(config.t_final / config.dt)
    rows = [
        ("default 10 s run (continuous RK4, dt = 1 ms)", f"{main_run:.2f} s"),
        ("  per simulated second", f"{main_run / config.t_final:.3f} s"),
        ("  per RK4 stage (controller + plant)", f"{main_run / stages * 1e6:.0f} us"),
    ]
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

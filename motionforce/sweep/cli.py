"""``motionforce sweep STUDY.toml --workers N [--scheduler ADDR] --out DIR``.

Writes ``DIR/results.parquet`` (or ``results.csv`` with ``--format csv``), keeps finished
runs in ``DIR/cache/`` (``--cache`` elsewhere) so that a killed sweep restarts where it
stopped, draws the study's ``[[plot]]`` figures as ``DIR/<kind>_<metric>_<x>[_<y>].png``,
and prints a summary. ``--workers 0`` runs in this process without Dask.

A run's cache key covers the study's name, the builder's name, the run's parameters and
seed, the metrics and the package version, not the code: after editing a builder of your
own, delete the cache directory (or rename the study).

Exit codes: 0 every run succeeded, 1 some runs failed (they are rows of the table),
2 a bad study file or option (nothing ran).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from ..errors import MotionForceError, StudyError

__all__ = ["add_arguments", "add_subparser", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The sweep options (shared by ``python -m motionforce.sweep`` and the subcommand)."""
    parser.add_argument("study", help="the study file (TOML; see motionforce.sweep.study)")
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="Dask LocalCluster worker processes (default: one per core; 0: serially here)",
    )
    parser.add_argument(
        "--scheduler", default=None, help="address of a running Dask scheduler (tcp://host:port)"
    )
    parser.add_argument("--out", default="out/sweep", help="output directory")
    parser.add_argument("--cache", default=None, help="run cache directory (default OUT/cache)")
    parser.add_argument("--format", choices=("parquet", "csv"), default="parquet")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-plots", action="store_true", help="skip the [[plot]] figures")


def add_subparser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``sweep`` to a top-level CLI's ``add_subparsers()`` object; the parsed namespace
    gets ``func`` = :func:`run_from_args`."""
    p = subparsers.add_parser(
        "sweep", help="run a robustness / tuning study (Dask)", description=__doc__
    )
    add_arguments(p)
    p.set_defaults(func=run_from_args)
    return p


def run_from_args(args: argparse.Namespace) -> int:
    """Run a parsed ``sweep`` command; returns the exit code."""
    from .plots import heatmap, robustness_curve
    from .run import dask_client, run_study
    from .study import load_study

    try:
        study = load_study(args.study)
        if args.workers < 0:
            raise StudyError(f"--workers must be >= 0, got {args.workers}.")
    except StudyError as exc:
        print(f"motionforce sweep: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache = Path(args.cache) if args.cache else out / "cache"
    progress = not args.no_progress
    try:
        if args.scheduler is None and args.workers == 0:
            result = run_study(study, None, cache=cache, progress=progress)
        else:
            with dask_client(max(args.workers, 1), args.scheduler) as client:
                result = run_study(study, client, cache=cache, progress=progress)
    except MotionForceError as exc:
        print(f"motionforce sweep: error: {exc}", file=sys.stderr)
        return 2
    table_path = result.table.save(out / f"results.{args.format}")
    figures = []
    if not args.no_plots and study.plots:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        for spec in study.plots:
            if spec.kind == "heatmap" and spec.y is not None:
                fig = heatmap(result.table, spec.x, spec.y, spec.metric)
            else:
                fig = robustness_curve(result.table, spec.x, spec.metric, group=spec.y)
            name = "_".join(s for s in (spec.kind, spec.metric, spec.x, spec.y) if s) + ".png"
            fig.savefig(out / name, dpi=110)
            plt.close(fig)
            figures.append(name)
    print(
        f"study {study.name!r}: {len(result.table)} runs ({result.ran} run now, "
        f"{result.cached} from the cache), {result.failed} failed, "
        f"{result.wall_time_s:.2f} s\ntable: {table_path}"
    )
    for name in figures:
        print(f"figure: {out / name}")
    failed = [r for r in result.table if r["status"] != "ok"]
    for r in failed[:5]:
        print(f"  run {r['run']} failed: {r['error'][:200]}")
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    """``python -m motionforce.sweep STUDY.toml ...``; returns the exit code."""
    parser = argparse.ArgumentParser(prog="motionforce sweep", description=__doc__)
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))

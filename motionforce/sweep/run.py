"""Running a study: serially, on any ``concurrent.futures.Executor``, or on Dask.

Each run is one task (:func:`run_task`): build, simulate, measure, in the worker. A run
that raises becomes a row with ``status = "failed"`` and the reason; it never stops the
sweep. Finished runs go to the :class:`~motionforce.sweep.results.RunCache` as they
arrive, so a killed sweep restarts where it stopped: the successful ones and those that
failed with a :class:`~motionforce.MotionForceError` (a consequence of their inputs, such
as a lost contact). A run that failed with another exception (a bug in a user's builder,
an exhausted machine) and a task lost to the infrastructure (a worker killed more often
than the scheduler allows, a broken process pool) are failed rows too, but are not cached:
a restart runs them again. The cache key does not cover the code: after changing a
builder or a metric, rename the study or use a new cache directory.

Dask distributed is the scale-out engine: :func:`dask_client` starts a ``LocalCluster``
of worker processes (one thread each) or connects to a scheduler address, and closes what
it started. A worker that dies mid-run has its tasks rescheduled on the others by the
scheduler (up to ``distributed.scheduler.allowed-failures`` times per task).

The ``warnings`` column records the warnings a run issued; Python's warning filters are
shared by the threads of a process, so with a ``ThreadPoolExecutor`` a run's column may
show another thread's warnings (use processes: Dask, ``ProcessPoolExecutor``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from ..errors import MotionForceError, SweepError
from .results import ResultTable, Row, RunCache, nan_row
from .study import Study, Task

__all__ = ["RunOutcome", "SweepResult", "dask_client", "run_study", "run_task"]


class RunOutcome(NamedTuple):
    """What a worker returns: the run's row, and whether it may be cached (see above)."""

    row: Row
    cacheable: bool


def run_task(task: Task) -> RunOutcome:
    """One run: build, simulate, measure; a raised exception becomes the failure reason."""
    start = time.perf_counter()
    metric_cols = [c for m in task.metrics for c in m.columns]
    row: Row = {"run": task.point.index, "seed": task.point.seed, **task.point.params}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            trial = task.builder(task.resolved, task.point.seed)
            log = trial.simulate()
            values: dict[str, float] = {}
            for m in task.metrics:
                values.update(m.measure(log, trial))
            row.update(values)
            status, error, cacheable = "ok", "", True
        except Exception as exc:  # a failed run is a row, not a crash of the sweep
            row.update(nan_row(metric_cols))
            status, error = "failed", f"{type(exc).__name__}: {' '.join(str(exc).split())}"
            cacheable = isinstance(exc, MotionForceError)
    kinds = sorted({w.category.__name__ for w in caught})
    row.update(
        status=status,
        error=error,
        warnings=";".join(kinds),
        wall_time_s=time.perf_counter() - start,
        version=task.version,
        key=task.key,
    )
    return RunOutcome(row, cacheable)


def _lost(task: Task, exc: BaseException) -> Row:
    row: Row = {"run": task.point.index, "seed": task.point.seed, **task.point.params}
    row.update(nan_row([c for m in task.metrics for c in m.columns]))
    row.update(
        status="failed",
        error=f"{type(exc).__name__} (executor): {' '.join(str(exc).split())}",
        warnings="",
        wall_time_s=float("nan"),
        version=task.version,
        key=task.key,
    )
    return row


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep.

    Attributes:
        table: the tidy table (one row per run, in study order).
        ran: runs executed now; cached: runs taken from the cache; failed: failed rows.
        wall_time_s: the sweep's wall time, s.
    """

    table: ResultTable
    ran: int
    cached: int
    failed: int
    wall_time_s: float


def _is_dask_client(obj: Any) -> bool:
    try:
        from distributed import Client
    except ImportError:
        return False
    return isinstance(obj, Client)


def run_study(
    study: Study,
    executor: cf.Executor | Any | None = None,
    *,
    cache: str | Path | RunCache | None = None,
    progress: bool = False,
    on_row: Callable[[Row], None] | None = None,
) -> SweepResult:
    """Run every run of ``study`` not already in ``cache``.

    Args:
        study: the :class:`Study`.
        executor: ``None`` (serially, in this process), any ``concurrent.futures.Executor``
            (e.g. a ``ProcessPoolExecutor``), or a ``distributed.Client``
            (:func:`dask_client`).
        cache: a directory (or :class:`RunCache`) of finished runs; None: no cache.
        progress: show a tqdm progress bar.
        on_row: called in this process with each new row as it arrives.

    Returns:
        :class:`SweepResult`.
    """
    start = time.perf_counter()
    store = cache if isinstance(cache, RunCache) or cache is None else RunCache(cache)
    rows: dict[int, Row] = {}
    pending: list[Task] = []
    for task in study.tasks():
        hit = store.get(task.key) if store is not None else None
        if hit is not None:
            rows[task.point.index] = hit
        else:
            pending.append(task)
    n_cached = len(rows)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(study), initial=n_cached, desc=study.name, unit="run")

    def done(task: Task, row: Row, keep: bool) -> None:
        rows[task.point.index] = row
        if keep and store is not None:
            store.put(task.key, row)
        if on_row is not None:
            on_row(row)
        if bar is not None:
            bar.update(1)

    try:
        if executor is None:
            for task in pending:
                done(task, *run_task(task))
        elif _is_dask_client(executor):
            _run_dask(executor, pending, done)
        elif isinstance(executor, cf.Executor):
            futures = {executor.submit(run_task, t): t for t in pending}
            for fut in cf.as_completed(futures):
                task = futures[fut]
                try:
                    outcome = fut.result()
                except Exception as exc:  # lost to the executor, not to the run's inputs
                    outcome = RunOutcome(_lost(task, exc), False)
                done(task, *outcome)
        else:
            raise SweepError(
                "executor must be None, a concurrent.futures.Executor or a distributed.Client, "
                f"got {type(executor).__name__}."
            )
    finally:
        if bar is not None:
            bar.close()
    ordered = tuple(rows[i] for i in sorted(rows))
    return SweepResult(
        table=ResultTable(study.columns, ordered),
        ran=len(pending),
        cached=n_cached,
        failed=sum(1 for r in ordered if r["status"] != "ok"),
        wall_time_s=time.perf_counter() - start,
    )


def _run_dask(client: Any, pending: list[Task], done: Callable[[Task, Row, bool], None]) -> None:
    from distributed import as_completed

    futures = {
        client.submit(run_task, t, key=f"motionforce-run-{t.key}", pure=False): t for t in pending
    }
    for fut in as_completed(list(futures)):
        task = futures[fut]
        try:
            outcome = fut.result()
        except Exception as exc:  # e.g. KilledWorker: lost too often, retried on a restart
            outcome = RunOutcome(_lost(task, exc), False)
        fut.release()
        done(task, *outcome)


@contextlib.contextmanager
def dask_client(workers: int = 2, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: on a new ``LocalCluster`` of ``workers`` processes (one
    thread each, no dashboard), or connected to ``scheduler`` (an address such as
    ``"tcp://10.0.0.5:8786"``). Whatever it started is closed on exit.

    Raises:
        SweepError: Dask distributed is not installed, or the scheduler cannot be reached.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise SweepError(
            "Dask distributed is not installed: pip install 'motionforce[sweep]'."
        ) from None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"cannot reach the Dask scheduler {scheduler!r}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise SweepError(f"workers must be an integer >= 1, got {workers!r}.")
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()

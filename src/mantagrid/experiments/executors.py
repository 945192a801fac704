"""Where trials run: the executor seam between the runner and the machines.

The runner (:mod:`mantagrid.experiments.runner`) decides *which* trials run (those without
a stored row) and shows progress; an executor decides *where*:

- ``local`` (the default): in this process for ``--jobs 1``, else a process pool of
  ``--jobs`` workers on this machine;
- ``ray``: every trial as a Ray task (``ray.remote``), on a local Ray instance started for
  the run (bound to 127.0.0.1, shut down at the end) or on a running cluster
  (``--address auto``, ``HOST:PORT``, or ``ray://HOST:PORT`` through Ray Client); see
  :mod:`mantagrid.experiments.ray_executor` and ``docs/cluster.md``.

Both run the same trial functions and make each row with the same
:func:`~mantagrid.experiments.rows.complete_row`, so a row is the same JSON whichever ran
it. On an interruption (Ctrl-C, SIGTERM, SIGHUP: ``KeyboardInterrupt``) both drop the queued
trials, end the running ones as interrupted and store no half-made row. Ray is imported only
by the Ray executor, when it is asked for.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Protocol

from mantagrid.errors import ExperimentError
from mantagrid.experiments.executor_spec import (
    CLUSTER_EXTRA,
    EXECUTORS,
    LOCAL_ADDRESS,
    ExecutorSpec,
    check_address,
    executor_spec,
)
from mantagrid.experiments.rows import TrialFunction, run_and_store
from mantagrid.experiments.trials import Trial
from mantagrid.interrupts import STOP_SIGNALS, stop_on_signals

__all__ = [
    "CLUSTER_EXTRA",
    "EXECUTORS",
    "LOCAL_ADDRESS",
    "WORKER_STOP_TIMEOUT_S",
    "ExecutorSpec",
    "LocalExecutor",
    "RowDone",
    "TrialExecutor",
    "check_address",
    "executor_spec",
    "make_executor",
    "open_executor",
]

WORKER_STOP_TIMEOUT_S = 30.0
"""How long an interrupted sweep waits for a worker to end its trial before killing it."""

RowDone = Callable[[Trial, dict[str, Any]], None]
"""Called in the runner's thread for each finished trial, its row already stored."""


class TrialExecutor(Protocol):
    """Runs trials somewhere and stores their rows under the sweep's folder."""

    def run(self, todo: Sequence[Trial], fn: TrialFunction, out_dir: Path, done: RowDone) -> None:
        """Run every trial of ``todo`` (run folders under ``out_dir/runs``), store each row
        under ``out_dir/rows`` and call ``done`` for it; on ``KeyboardInterrupt`` stop the
        queued and running trials (no row stored for them) and re-raise."""

    def close(self) -> None:
        """Release what the executor holds (a local Ray instance is shut down)."""


class LocalExecutor:
    """Trials on this machine: in this process for ``jobs == 1`` (or a single trial), else
    in a pool of ``jobs`` worker processes."""

    def __init__(self, jobs: int = 1) -> None:
        if jobs < 1:
            raise ExperimentError(f"jobs must be >= 1, got {jobs}")
        self.jobs = jobs

    def run(self, todo: Sequence[Trial], fn: TrialFunction, out_dir: Path, done: RowDone) -> None:
        if self.jobs == 1 or len(todo) <= 1:
            for trial in todo:
                done(trial, run_and_store(fn, trial, out_dir))
            return
        context = multiprocessing.get_context()
        stop = context.Event()
        pool = ProcessPoolExecutor(
            max_workers=self.jobs, mp_context=context, initializer=_init_worker, initargs=(stop,)
        )
        try:
            futures = {pool.submit(_run_in_worker, fn, t, out_dir): t for t in todo}
            for future in as_completed(futures):
                done(futures[future], future.result())
        except KeyboardInterrupt:  # Ctrl-C, SIGTERM, SIGHUP (mantagrid.interrupts)
            stop.set()  # before the workers are told: none starts another trial
            _stop_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True)

    def close(self) -> None:
        pass


_worker_stop: Any = None
"""In a worker process: the sweep's stop event (set when the sweep is interrupted)."""


def _init_worker(stop: Any) -> None:
    """A new worker: it keeps the sweep's stop event and drops the handlers it inherited
    from the parent (``stop_on_signals``), which would raise ``Interrupted`` in a worker
    waiting for work and print a traceback. Waiting, a worker ends quietly on SIGTERM and
    SIGHUP and ignores SIGINT (the parent takes Ctrl-C and stops the workers by SIGTERM);
    in a trial, :func:`_run_in_worker` makes SIGTERM and SIGHUP stop the trial."""
    global _worker_stop
    _worker_stop = stop
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_in_worker(fn: TrialFunction, trial: Trial, out_dir: Path) -> dict[str, Any]:
    """:func:`run_and_store` in a worker: not at all once the sweep is stopping (a trial
    already handed to the worker's queue), and interruptible by SIGTERM like the parent."""
    if _worker_stop is not None and _worker_stop.is_set():
        raise ExperimentError(f"trial {trial.key} not started: the sweep was interrupted")
    with stop_on_signals():
        return run_and_store(fn, trial, out_dir)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Stop an interrupted sweep at once: drop the queued trials and
    send the running workers SIGTERM, which ends their trials as interrupted (their run
    folders are closed and marked so; their rows are not stored, so a resume re-runs them),
    and wait for them (at most :data:`WORKER_STOP_TIMEOUT_S` each, then SIGKILL).
    Without this, leaving the pool would wait for every queued trial to run."""
    workers = list((pool._processes or {}).values())  # shutdown forgets them
    pool.shutdown(wait=False, cancel_futures=True)
    for process in workers:
        if process.is_alive():
            process.terminate()
    for process in workers:  # let each close its run folder, but not forever
        process.join(WORKER_STOP_TIMEOUT_S)
        if process.is_alive():
            process.kill()


def make_executor(spec: ExecutorSpec, jobs: int = 1) -> TrialExecutor:
    """The executor of ``spec``; under Ray ``jobs`` is the number of trials in flight (and
    the CPUs of a local instance). Nothing starts until it runs a trial."""
    if spec.kind == "ray":
        from mantagrid.experiments.ray_executor import RayExecutor

        return RayExecutor(jobs, spec.address)
    return LocalExecutor(jobs)


@contextlib.contextmanager
def open_executor(spec: ExecutorSpec, jobs: int = 1) -> Iterator[TrialExecutor]:
    """:func:`make_executor`, closed when the block ends (a local Ray instance stops)."""
    executor = make_executor(spec, jobs)
    try:
        yield executor
    finally:
        executor.close()

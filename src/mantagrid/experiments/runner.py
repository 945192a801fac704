"""Running an experiment: its trials (resumable, in parallel processes), then its report.

Every finished trial's row is stored as JSON under ``<out>/rows/``: a sweep that was cut
off resumes where it stopped (a stored row is reused when its seed and definition match the
trial's), and every number in a table can be traced to its row and re-run from it. Rows
are written through a temporary file, so a row on disk is always complete.
"""

from __future__ import annotations

import json
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from mantagrid.errors import ExperimentError
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import Experiment, ExperimentReport, ReportContext
from mantagrid.experiments.trials import Trial
from mantagrid.interrupts import stop_on_signals
from mantagrid.progress import CountProgress, NullProgress

TrialFunction = Callable[[Trial, Path], dict[str, Any]]
"""``fn(trial, runs_dir) -> row``; picklable (it may run in a worker process)."""

WORKER_STOP_TIMEOUT_S = 30.0
"""How long an interrupted sweep waits for a worker to end its trial before killing it."""


def row_path(out_dir: Path, key: str) -> Path:
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in key)
    return out_dir / "rows" / f"{safe}.json"


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot store {type(value).__name__} in a result row")


def _run_one(fn: TrialFunction, trial: Trial, out_dir: Path) -> dict[str, Any]:
    row = fn(trial, out_dir / "runs")
    row = {"trial": trial.key, "seed": trial.seed, **row}
    if trial.definition:
        row["definition"] = trial.definition
    path = row_path(out_dir, trial.key)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(row, indent=1, default=_json_default))
    os.replace(tmp, path)
    return row


_worker_stop: Any = None
"""In a worker process: the sweep's stop event (set when the sweep is interrupted)."""


def _init_worker(stop: Any) -> None:
    global _worker_stop
    _worker_stop = stop


def _run_in_worker(fn: TrialFunction, trial: Trial, out_dir: Path) -> dict[str, Any]:
    """:func:`_run_one` in a worker: not at all once the sweep is stopping (a trial already
    handed to the worker's queue), and interruptible by SIGTERM like the parent."""
    if _worker_stop is not None and _worker_stop.is_set():
        raise ExperimentError(f"trial {trial.key} not started: the sweep was interrupted")
    with stop_on_signals():
        return _run_one(fn, trial, out_dir)


def stored_row(out_dir: Path, trial: Trial) -> dict[str, Any] | None:
    """The row of ``trial`` stored under ``out_dir/rows`` (same seed and definition), or
    None: the trial runs (again) when the sweep runs."""
    path = row_path(out_dir, trial.key)
    if not path.is_file():
        return None
    stored: dict[str, Any] = json.loads(path.read_text())
    if stored.get("seed", trial.seed) != trial.seed:
        return None
    if stored.get("definition", "") != trial.definition:
        return None
    return stored


def run_trials(
    trials: Sequence[Trial],
    fn: TrialFunction,
    out_dir: Path,
    *,
    jobs: int = 1,
    show_progress: bool = True,
    description: str = "trials",
) -> list[dict[str, Any]]:
    """Run every trial not already stored under ``out_dir/rows`` (with the same seed and
    definition); return all rows in trial order."""
    keys = [t.key for t in trials]
    if len(set(keys)) != len(keys):
        raise ExperimentError("trial keys must be unique")
    if jobs < 1:
        raise ExperimentError(f"jobs must be >= 1, got {jobs}")
    out_dir.mkdir(parents=True, exist_ok=True)
    rows: dict[str, dict[str, Any]] = {}
    todo: list[Trial] = []
    for trial in trials:
        stored = stored_row(out_dir, trial)
        if stored is None:
            todo.append(trial)
        else:
            rows[trial.key] = stored
    progress: CountProgress | NullProgress = (
        CountProgress(description, len(trials), len(rows)) if show_progress else NullProgress()
    )
    with progress:
        if jobs == 1 or len(todo) <= 1:
            for trial in todo:
                rows[trial.key] = _run_one(fn, trial, out_dir)
                progress.advance(trial.key)
        else:
            context = multiprocessing.get_context()
            stop = context.Event()
            pool = ProcessPoolExecutor(
                max_workers=jobs, mp_context=context, initializer=_init_worker, initargs=(stop,)
            )
            try:
                futures = {pool.submit(_run_in_worker, fn, t, out_dir): t for t in todo}
                for future in as_completed(futures):
                    trial = futures[future]
                    rows[trial.key] = future.result()
                    progress.advance(trial.key)
            except KeyboardInterrupt:  # Ctrl-C, SIGTERM, SIGHUP (mantagrid.interrupts)
                stop.set()  # before the workers are told: none starts another trial
                _stop_workers(pool)
                raise
            finally:
                pool.shutdown(wait=True)
    return [rows[k] for k in keys]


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


def run_experiment(experiment: Experiment, options: ExperimentOptions) -> ExperimentReport:
    """Run ``experiment``'s trials for ``options`` (resuming) and write its report."""
    rows = run_trials(
        experiment.trials(options),
        experiment.run_trial,
        options.out_dir,
        jobs=options.jobs,
        show_progress=options.show_progress,
        description=experiment.name,
    )
    context = ReportContext(options.out_dir, options, experiment.command(options))
    return experiment.report(rows, context)

"""Running an experiment: its trials (resumable, on an executor), then its report.

Every finished trial's row is stored as JSON under ``<out>/rows/``: a sweep that was cut
off resumes where it stopped (a stored row is reused when its seed and definition match the
trial's; those trials are never sent to an executor), and every number in a table can be
traced to its row and re-run from it. Rows are written through a temporary file, so a row
on disk is always complete (:mod:`mantagrid.experiments.rows`). Where the other trials run
is the executor's business (:mod:`mantagrid.experiments.executors`): this process or a pool
of ``--jobs`` processes (``local``), or Ray tasks (``ray``).
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import Any

from mantagrid.errors import ExperimentError
from mantagrid.experiments.executors import (
    WORKER_STOP_TIMEOUT_S,
    LocalExecutor,
    TrialExecutor,
    open_executor,
)
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import Experiment, ExperimentReport, ReportContext
from mantagrid.experiments.rows import TrialFunction, row_path, stored_row
from mantagrid.experiments.trials import Trial
from mantagrid.progress import CountProgress, NullProgress

__all__ = [
    "WORKER_STOP_TIMEOUT_S",
    "TrialFunction",
    "row_path",
    "run_experiment",
    "run_trials",
    "stored_row",
]


def run_trials(
    trials: Sequence[Trial],
    fn: TrialFunction,
    out_dir: Path,
    *,
    jobs: int = 1,
    show_progress: bool = True,
    description: str = "trials",
    executor: TrialExecutor | None = None,
) -> list[dict[str, Any]]:
    """Run every trial not already stored under ``out_dir/rows`` (with the same seed and
    definition) on ``executor`` (default: the local one with ``jobs``); return all rows in
    trial order."""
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

    def done(trial: Trial, row: dict[str, Any]) -> None:
        rows[trial.key] = row
        progress.advance(trial.key)

    with progress:
        if todo:
            (executor or LocalExecutor(jobs)).run(todo, fn, out_dir, done)
    return [rows[k] for k in keys]


def run_experiment(
    experiment: Experiment,
    options: ExperimentOptions,
    executor: TrialExecutor | None = None,
) -> ExperimentReport:
    """Run ``experiment``'s trials for ``options`` (resuming) and write its report; on
    ``executor`` if given, else on the one ``options`` name (opened and closed here)."""
    opened: AbstractContextManager[TrialExecutor] = (
        open_executor(options.executor_spec(), options.jobs)
        if executor is None
        else nullcontext(executor)
    )
    with opened as chosen:
        rows = run_trials(
            experiment.trials(options),
            experiment.run_trial,
            options.out_dir,
            jobs=options.jobs,
            show_progress=options.show_progress,
            description=experiment.name,
            executor=chosen,
        )
    context = ReportContext(options.out_dir, options, experiment.command(options))
    return experiment.report(rows, context)

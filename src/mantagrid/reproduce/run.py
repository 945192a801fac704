"""Running a reproduction: every part through the experiment runner (resumable rows,
parallel jobs, the runner's own progress), progress for the whole, then the claims and the
report.

Each part runs with :func:`~mantagrid.experiments.runner.run_experiment` into
``OUT/<part>/``, so a reproduction that was stopped (Ctrl-C, SIGTERM: the runner stops its
workers and stores no half-made row) resumes where it stopped: the trials whose rows are
stored are not run again. ``OUT/run.json`` says what the last invocation ran and how long
it took; the report itself depends only on the rows, the code and the versions.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mantagrid.experiments.executors import TrialExecutor, executor_spec, open_executor
from mantagrid.experiments.runner import run_experiment, stored_row
from mantagrid.reproduce.claims import ClaimResult, judge_all
from mantagrid.reproduce.plan import PlannedPart, RunSettings, plan
from mantagrid.reproduce.report import ReportFiles, write_report
from mantagrid.reproduce.rules import plural

Say = Callable[[str], None]


@dataclass(frozen=True)
class Reproduction:
    """What a reproduction made: the claims decided, the report's files, what it ran."""

    results: list[ClaimResult]
    files: ReportFiles
    trials_total: int
    trials_reused: int
    elapsed_s: float

    @property
    def trials_run(self) -> int:
        return self.trials_total - self.trials_reused


def _count(planned: PlannedPart) -> tuple[int, int]:
    """The part's trials, and how many of them are stored already."""
    trials = planned.experiment.trials(planned.options)
    done = sum(stored_row(planned.options.out_dir, t) is not None for t in trials)
    return len(trials), done


def _rows(planned: PlannedPart) -> list[dict[str, Any]]:
    """The part's stored rows (every trial of the part, after it ran)."""
    rows = []
    for trial in planned.experiment.trials(planned.options):
        row = stored_row(planned.options.out_dir, trial)
        if row is not None:
            rows.append(row)
    return rows


def _clock(seconds: float) -> str:
    minutes, secs = divmod(int(seconds), 60)
    return f"{minutes}:{secs:02d}"


def reproduce(settings: RunSettings, say: Say = print) -> Reproduction:
    """Run every part of the plan (resuming), decide the claims, write the report; every
    part's trials on one executor (one Ray instance or connection for the whole run)."""
    with open_executor(executor_spec(settings.executor, settings.address), settings.jobs) as ex:
        return _reproduce(settings, say, ex)


def _reproduce(settings: RunSettings, say: Say, executor: TrialExecutor) -> Reproduction:
    start = time.monotonic()
    parts = plan(settings)
    counts = [_count(p) for p in parts]
    total = sum(n for n, _ in counts)
    reused = sum(d for _, d in counts)
    kind = "quick" if settings.quick else "full"
    say(f"reproduce ({kind}): {len(parts)} parts, {total} trials into {settings.out_dir}")
    if reused:
        say(f"resuming: {reused} of {total} trials already done (their rows are kept)")
    done = reused
    for k, (planned, (n, stored)) in enumerate(zip(parts, counts, strict=True), start=1):
        say(
            f"[part {k}/{len(parts)}] {planned.part.name}: {plural(n, 'trial')}, "
            f"{stored} done already; "
            f"whole: {done} of {total} done, {_clock(time.monotonic() - start)} elapsed"
        )
        try:
            run_experiment(planned.experiment, planned.options, executor)
        except KeyboardInterrupt:  # Ctrl-C, SIGTERM: the runner stored every finished row
            now = sum(_count(p)[1] for p in parts)
            say(
                f"stopped in part {k}/{len(parts)} ({planned.part.name}): {now} of {total} "
                "trials done; the same command resumes there"
            )
            raise
        done += n - stored
    rows_by_part = {p.part.name: _rows(p) for p in parts}
    commands = {p.part.name: p.command for p in parts}
    results = judge_all(rows_by_part, quick=settings.quick, commands=commands)
    files = write_report(results, parts, settings)
    elapsed = time.monotonic() - start
    say(f"whole: {total} of {total} trials done, {_clock(elapsed)} elapsed")
    _write_run_record(settings, total, reused, elapsed)
    return Reproduction(results, files, total, reused, elapsed)


def _write_run_record(settings: RunSettings, total: int, reused: int, elapsed: float) -> None:
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    record = {
        "command": settings.command(),
        "trials": total,
        "trials_reused": reused,
        "trials_run": total - reused,
        "elapsed_s": round(elapsed, 1),
        "cpu_count": os.cpu_count(),
        "load_average_at_end": None if load is None else [round(v, 2) for v in load],
    }
    path = settings.out_dir / "run.json"
    path.write_text(json.dumps(record, indent=1) + "\n")

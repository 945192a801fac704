"""The reach-suite experiment: drawn tasks as trials, one reach each, the summary tables."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from mantagrid.experiments.episodes import leg_summary, simulate_reach_sequence
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext, experiment_command
from mantagrid.experiments.reach_suite.summary import by, overall
from mantagrid.experiments.reach_suite.tasks import GRIDS, SuiteTask, draw_tasks
from mantagrid.experiments.tables import write_table
from mantagrid.experiments.trials import (
    Trial,
    config_digest,
    on_options_backend,
    trial_backend,
    trial_backend_options,
    trial_reach_config,
)

SUITE_SEED = 2026
"""The seed the tasks are drawn from (the same tasks on every machine)."""
TASKS = 100
QUICK_TASKS = 12
TIMEOUT_BASE_S = 40.0
TIMEOUT_PER_HOP_S = 15.0
"""A task's time limit: 40 s plus 15 s per module hop of its shortest route."""
TASK_COLUMNS = [
    "task",
    "grid",
    "object",
    "hops",
    "success",
    "final_error_m",
    "time_s",
    "transfers",
    "retries",
    "outcome",
    "reason",
]
FIGURE_COLUMNS = [
    "tasks",
    "reached",
    "success_rate",
    "median_time_s",
    "p95_time_s",
    "median_final_error_m",
    "failures",
]


def suite_tasks(options: ExperimentOptions) -> list[SuiteTask]:
    """The tasks of a run: ``--repeats N`` of them (default 100; ``--quick``: 12), on the
    ``--grid`` only if one is given."""
    n = options.repeats or (QUICK_TASKS if options.quick else TASKS)
    grids = (options.grid,) if options.grid else GRIDS
    return draw_tasks(n, draw_seed(options), grids)


def draw_seed(options: ExperimentOptions) -> int:
    """The seed the run's tasks are drawn from: ``--draw-seed``, or the suite's own."""
    return SUITE_SEED if options.draw_seed is None else options.draw_seed


class ReachSuite:
    """Randomized reach tasks over grids, objects, starts and targets (see the package)."""

    name = "reach-suite"

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        mode = options.mode or "closed-loop"
        out = []
        for task in suite_tasks(options):
            params = {**asdict(task), "object": task.object_label, "hops": task.hops, "mode": mode}
            key = f"t{task.index:03d}-{task.grid}-{task.object_label}-{mode}"
            out.append(Trial(key, params, task.index, config_digest(params)))
        return on_options_backend(
            out,
            options,
            tuned=True,
        )

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        p = trial.params
        timeout = TIMEOUT_BASE_S + TIMEOUT_PER_HOP_S * int(p["hops"])
        run = simulate_reach_sequence(
            grid=p["grid"],
            object_name=p["object_spec"],
            start=tuple(p["start"]),
            targets=[tuple(p["target"])],
            config=trial_reach_config(trial, mode=p["mode"], timeout_s=timeout),
            seed=trial.seed,
            runs_dir=runs_dir,
            name=f"{self.name}-{trial.key}",
            backend=trial_backend(trial),
            backend_options=trial_backend_options(trial),
            figure=False,
        )
        last = run.results[-1] if run.results else None
        return {
            **{k: v for k, v in p.items() if k not in ("fabric_config",)},
            "task": trial.key,
            **leg_summary(run.results, 1),
            "reason": last.reason if last else "",
            "timeout_s": timeout,
            "run_dir": str(run.run_dir),
        }

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        out, command = context.out_dir, context.command
        seed = draw_seed(context.options)
        files: list[Path] = []
        tables = []
        for name, key, title in (
            ("summary", None, "Reach suite: every task"),
            ("by-object", "object", "Reach suite: per object"),
            ("by-hops", "hops", "Reach suite: per number of module hops"),
            ("by-grid", "grid", "Reach suite: per grid"),
        ):
            table_rows = overall(rows) if key is None else by(rows, key, _order(key))
            columns = ["group" if key is None else key, *FIGURE_COLUMNS]
            md, csv_path, table = write_table(
                out, name, columns, table_rows, title=title, command=command
            )
            files += [md, csv_path]
            tables.append(table)
        md, csv_path, _ = write_table(
            out, "tasks", TASK_COLUMNS, rows, title="Reach suite: the tasks", command=command
        )
        files += [md, csv_path]
        notes = (
            f"Tasks drawn from seed {seed} (mantagrid.experiments.reach_suite.tasks); "
            f"a task is reached within 0.03 m and under 5 cm/s for 1 s, within "
            f"{TIMEOUT_BASE_S:g} s + {TIMEOUT_PER_HOP_S:g} s per hop."
        )
        return ExperimentReport(self.name, "\n\n".join(tables), files, notes)


def _order(key: str) -> Any:
    if key == "hops":
        return int
    if key == "grid":
        return lambda g: tuple(int(v) for v in str(g).split("x"))
    return str


EXPERIMENT = ReachSuite()

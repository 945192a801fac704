"""The target-reaching experiment: trials, one trial, the report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mantagrid.experiments.episodes import leg_summary, simulate_reach_sequence
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext, experiment_command
from mantagrid.experiments.reference import paper_reference
from mantagrid.experiments.tables import mean, write_table
from mantagrid.experiments.target_reaching.figure import target_reaching_figure
from mantagrid.experiments.trials import (
    Trial,
    on_options_backend,
    trial_backend,
    trial_backend_options,
    trial_reach_config,
)
from mantagrid.layout import Layout

OBJECTS = ("sphere", "cube", "puck", "apple", "cylinder", "egg", "dice")
TASKS: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "2x2": ((-0.30, 0.20), (0.20, -0.30)),
    "3x3": ((-0.55, 0.45), (0.05, -0.05)),
}
MODES = ("timed", "closed-loop")
TRIAL_COLUMNS = [
    "grid",
    "mode",
    "object",
    "success",
    "final_error_m",
    "time_s",
    "transfers",
    "retries",
    "outcome",
]
SUMMARY_COLUMNS = [
    "grid",
    "mode",
    "objects",
    "reached",
    "success_rate",
    "mean_error_reached_m",
    "mean_time_reached_s",
]


def task_for(grid: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """Start and target on ``grid``: the paper's, or M0 to the last module, off-centre."""
    if grid in TASKS:
        return TASKS[grid]
    layout = Layout.from_grid(grid)
    sx, sy = layout.module_center(0)
    tx, ty = layout.module_center(layout.n_modules - 1)
    return (sx - 0.05, sy - 0.05), (tx + 0.05, ty - 0.05)


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Success rate, mean error and time of the reached, per (grid, mode)."""
    summary = []
    for grid in sorted({r["grid"] for r in rows}):
        for mode in [m for m in MODES if any(r["mode"] == m for r in rows)]:
            group = [r for r in rows if r["grid"] == grid and r["mode"] == mode]
            if not group:
                continue
            reached = [r for r in group if r["success"]]
            summary.append(
                {
                    "grid": grid,
                    "mode": mode,
                    "objects": len(group),
                    "reached": len(reached),
                    "success_rate": len(reached) / len(group),
                    "mean_error_reached_m": mean([r["final_error_m"] for r in reached]),
                    "mean_time_reached_s": mean([r["time_s"] for r in reached]),
                }
            )
    return summary


class TargetReaching:
    """Each object from a start in one module to a target in another (see the package)."""

    name = "target-reaching"

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        objects = ("sphere", "puck") if options.quick else OBJECTS
        grids = [options.grid] if options.grid else (["2x2"] if options.quick else list(TASKS))
        modes = [options.mode] if options.mode else list(MODES)
        out = [
            Trial(f"{grid}-{mode}-{obj}", {"grid": grid, "mode": mode, "object": obj}, 0)
            for grid in grids
            for mode in modes
            for obj in objects
        ]
        return on_options_backend(
            out,
            options,
            tuned=True,
        )

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        grid, mode, obj = trial.params["grid"], trial.params["mode"], trial.params["object"]
        start, target = task_for(grid)
        run = simulate_reach_sequence(
            grid=grid,
            object_name=obj,
            start=start,
            targets=[target],
            config=trial_reach_config(trial, mode=mode),
            seed=trial.seed,
            runs_dir=runs_dir,
            name=f"{self.name}-{trial.key}",
            backend=trial_backend(trial),
            backend_options=trial_backend_options(trial),
        )
        return {
            **trial.params,
            **leg_summary(run.results, 1),
            "run_dir": str(run.run_dir),
            "track": run.track[:, 1:].round(4).tolist(),
            "start": list(start),
            "target": list(target),
        }

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        ref = paper_reference()["experiments"]["target_reaching"]
        notes = (
            f"Paper (2x2 hardware): {ref['success']} of {len(ref['objects'])} objects reach the "
            f"{ref['threshold_m']} m threshold, mean error < {ref['mean_error_m']['max']} m. "
            "Final error: distance from the target when the task ended (reached = within the "
            "threshold for 1 s at under 5 cm/s)."
        )
        out = context.out_dir
        md, csv_path, table = write_table(
            out,
            "trials",
            TRIAL_COLUMNS,
            rows,
            title="Target reaching: every trial",
            command=context.command,
        )
        md2, csv2, summary_table = write_table(
            out,
            "summary",
            SUMMARY_COLUMNS,
            summarise(rows),
            title="Target reaching: summary beside the paper",
            notes=notes,
            command=context.command,
        )
        figure = target_reaching_figure(rows, out / "target-reaching.png")
        return ExperimentReport(
            self.name, summary_table + "\n\n" + table, [md, csv_path, md2, csv2, figure], notes
        )


EXPERIMENT = TargetReaching()

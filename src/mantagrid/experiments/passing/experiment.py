"""The passing experiment: trials, one trial, the report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.experiments.episodes import leg_summary, simulate_reach_sequence
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.passing.figure import passing_figure
from mantagrid.experiments.passing.metrics import positional_deviation
from mantagrid.experiments.protocol import ExperimentReport, ReportContext, experiment_command
from mantagrid.experiments.reference import paper_reference
from mantagrid.experiments.tables import mean, write_table
from mantagrid.experiments.trials import (
    Trial,
    on_options_backend,
    trial_backend,
    trial_backend_options,
    trial_reach_config,
)
from mantagrid.layout import Layout

OBJECTS = ("apple", "sphere", "dice", "puck", "cylinder", "cube")
TRIALS = 3


class Passing:
    """Each object from the centre of M0 to M2 and back (see the package docstring)."""

    name = "passing"

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        objects = ("sphere", "puck") if options.quick else OBJECTS
        n = 2 if options.quick else TRIALS
        n = min(n, options.repeats or n)
        mode = options.mode or "timed"
        grid = options.grid or "2x2"
        return on_options_backend(
            [
                Trial(
                    f"{grid}-{mode}-{obj}-{k}", {"grid": grid, "mode": mode, "object": obj}, seed=k
                )
                for obj in objects
                for k in range(n)
            ],
            options,
            tuned=True,
        )

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        grid, mode, obj = trial.params["grid"], trial.params["mode"], trial.params["object"]
        layout = Layout.from_grid(grid)
        m0, m2 = layout.module_center(0), layout.module_center(layout.cols)
        run = simulate_reach_sequence(
            grid=grid,
            object_name=obj,
            start=m0,
            targets=[m2, m0],
            config=trial_reach_config(trial, mode=mode),
            seed=trial.seed,
            runs_dir=runs_dir,
            name=f"{self.name}-{trial.key}",
            backend=trial_backend(trial),
            backend_options=trial_backend_options(trial),
        )
        # split the track at the end of the first leg
        legs: list[list[list[float]]] = [[], []]
        t_split = run.results[0].time_s if run.results else float("inf")
        t0 = run.track[0, 0] if run.track.shape[0] else 0.0
        for t, x, y in run.track:
            legs[0 if t - t0 <= t_split else 1].append([round(x, 4), round(y, 4)])
        return {
            **trial.params,
            **leg_summary(run.results, 2),
            "run_dir": str(run.run_dir),
            "legs": legs,
        }

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        ref = paper_reference()["experiments"]["passing"]
        summary = []
        for obj in [o for o in OBJECTS if any(r["object"] == o for r in rows)]:
            group = [r for r in rows if r["object"] == obj]
            deviations = [
                positional_deviation([np.array(r["legs"][leg]) for r in group if r["success"]])
                for leg in (0, 1)
            ]
            summary.append(
                {
                    "object": obj,
                    "mode": group[0]["mode"],
                    "trials": len(group),
                    "both_legs_reached": sum(r["success"] for r in group),
                    "mean_deviation_m": mean(deviations),
                    "paper_max_m": ref["mean_positional_deviation_m"]["max"],
                    "mean_final_error_m": mean([r["final_error_m"] for r in group if r["success"]]),
                    "retries": sum(r["retries"] for r in group),
                }
            )
        notes = (
            "Paper (2x2 hardware): mean positional deviation across trials within "
            f"{ref['mean_positional_deviation_m']['max']} m for every object. "
            "Deviation: see mantagrid.experiments.passing (arc-length resampling, distance "
            "from the mean path, over trials whose two legs both reached). Paper's notes: "
            + ref["notes"]
            + "."
        )
        md, csv_path, table = write_table(
            context.out_dir,
            "summary",
            list(summary[0]) if summary else ["object"],
            summary,
            title="Object passing M0 → M2 → M0: repeatability beside the paper",
            notes=notes,
            command=context.command,
        )
        figure = passing_figure(rows, OBJECTS, context.out_dir / "passing.png")
        return ExperimentReport(self.name, table, [md, csv_path, figure], notes)


EXPERIMENT = Passing()

"""The multi-object experiment: trials, one trial, the report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mantagrid.experiments.multi_object.cases import CASES, SEEDS, case_tasks
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext, experiment_command
from mantagrid.experiments.reference import paper_reference
from mantagrid.experiments.tables import write_table
from mantagrid.experiments.trials import (
    Trial,
    on_options_backend,
    trial_platform,
    trial_reach_config,
)
from mantagrid.layout import Layout
from mantagrid.runtime.multi_job import MultiJobOptions, run_multi_job

OBJECT_COLUMNS = [
    "case",
    "mode",
    "seed",
    "object",
    "success",
    "final_error_m",
    "outcome",
    "makespan",
]
RUN_COLUMNS = [
    "case",
    "seed",
    "grid",
    "objects",
    "reached",
    "makespan",
    "replans",
    "arbitrations",
    "time_s",
]


def by_case(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per case: runs, runs in which every object reached, objects reached."""
    out = []
    for case in dict.fromkeys(r["case"] for r in rows):
        runs = [r for r in rows if r["case"] == case]
        out.append(
            {
                "case": case,
                "runs": len(runs),
                "all_reached": sum(r["reached"] == r["objects"] for r in runs),
                "objects_reached": sum(r["reached"] for r in runs),
                "objects": sum(r["objects"] for r in runs),
            }
        )
    return out


class MultiObject:
    """Conflict-free plans executed in parallel on one platform (see the package)."""

    name = "multi-object"

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        cases: tuple[str, ...] = CASES[:2] if options.quick else CASES
        if options.grid:
            cases = tuple(c for c in CASES if c.startswith(options.grid))
        mode = options.mode or "closed-loop"
        return on_options_backend(
            [
                Trial(
                    f"{case}-{mode}" + (f"-s{seed}" if seed else ""),
                    {"case": case, "mode": mode},
                    seed,
                )
                for case in cases
                for seed in range(1 if options.quick else SEEDS.get(case, 1))
            ],
            options,
            tuned=True,
        )

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        grid, tasks = case_tasks(trial.params["case"])
        options = MultiJobOptions(
            tasks=tasks,
            config=trial_reach_config(trial, mode=trial.params["mode"], timeout_s=150.0),
            seed=trial.seed,
            runs_dir=runs_dir,
            name=f"{self.name}-{trial.key}",
            show_progress=False,
        )
        with trial_platform(trial, Layout.from_grid(grid)) as platform:
            result, run_dir = run_multi_job(platform, options)
        return {
            **trial.params,
            "grid": grid,
            "objects": len(tasks),
            "reached": sum(r.success for r in result.results.values()),
            "makespan": result.makespan,
            "replans": len(result.plans) - 1,
            "arbitrations": result.arbitrations,
            "time_s": result.time_s,
            "per_object": [
                {
                    "object": r.object_name,
                    "success": r.success,
                    "outcome": r.outcome,
                    "final_error_m": r.final_error_m,
                    "modules_visited": r.modules_visited,
                }
                for r in result.results.values()
            ],
            "run_dir": str(run_dir),
        }

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        out, command = context.out_dir, context.command
        per_object = [
            {
                "case": r["case"],
                "mode": r["mode"],
                "seed": r["seed"],
                **o,
                "makespan": r["makespan"],
            }
            for r in rows
            for o in r["per_object"]
        ]
        ref = paper_reference()["experiments"]["multi_object"]
        notes = (
            f"Paper: 2x2 hardware {ref['hardware_2x2']['success']} objects reach within "
            f"{ref['hardware_2x2']['threshold_m']} m; 3x3 simulation with two spheres: "
            f"{ref['simulation_3x3']['success']}. Makespan: plan steps (one step = one pass or "
            "wait per object); figures: each run folder's trajectory.png."
        )
        md, csv_path, table = write_table(
            out,
            "summary",
            OBJECT_COLUMNS,
            per_object,
            notes=notes,
            command=command,
            title="Multi-object manipulation: every object's outcome",
        )
        md2, csv2, cases_table = write_table(
            out,
            "cases",
            RUN_COLUMNS,
            rows,
            command=command,
            title="Multi-object manipulation: per run",
        )
        md3, csv3, seeds_table = write_table(
            out,
            "seeds",
            ["case", "runs", "all_reached", "objects_reached", "objects"],
            by_case(rows),
            command=command,
            title="Multi-object manipulation: runs (seeds) in which every object reached",
        )
        figures = []
        for row in rows:
            src = Path(row["run_dir"]) / "trajectory.png"
            if src.is_file():
                suffix = f"-s{row['seed']}" if row["seed"] else ""
                dst = out / f"{row['case']}-{row['mode']}{suffix}.png"
                dst.write_bytes(src.read_bytes())
                figures.append(dst)
        return ExperimentReport(
            self.name,
            seeds_table + "\n\n" + cases_table + "\n\n" + table,
            [md, csv_path, md2, csv2, md3, csv3, *figures],
            notes,
        )


EXPERIMENT = MultiObject()

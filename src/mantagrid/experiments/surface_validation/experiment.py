"""The surface-validation experiment: trials, one trial, the report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mantagrid.experiments.options import DEFAULT_FABRIC, ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext
from mantagrid.experiments.surface_validation.analysis import (
    comparison,
    interference_table,
    passing_table,
    reach_table,
)
from mantagrid.experiments.surface_validation.cases import NAME, validation_trials
from mantagrid.experiments.surface_validation.figure import validation_figure
from mantagrid.experiments.surface_validation.suites import run_trial
from mantagrid.experiments.tables import write_table
from mantagrid.experiments.trials import Trial

TABLES = (
    ("passing", "Passing: the module each object ends in", passing_table),
    ("reach", "Target reaching M0 -> M3, closed loop", reach_table),
    ("interference", "Interference without compensation: passive RMSE_xy", interference_table),
)


class SurfaceValidation:
    """The same 2x2 scenarios on the fabric and the surface backends (see the package)."""

    name = NAME

    def command(self, options: ExperimentOptions) -> str:
        parts = ["mantagrid surface validate"]
        parts += ["--quick"] if options.quick else []
        if options.fabric_config is not None:
            parts.append(f"--fabric-config {options.fabric_config}")
        elif options.fabric != DEFAULT_FABRIC:
            parts.append(f"--fabric {options.fabric}")
        if options.surface_config is not None:
            parts.append(f"--surface-config {options.surface_config}")
        return " ".join(parts)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        return validation_trials(options)

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        return run_trial(trial, runs_dir)

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        out_dir, command = context.out_dir, context.command
        files: list[Path] = []
        tables = []
        for name, title, build in TABLES:
            table_rows = build(rows)
            if not table_rows:
                continue
            md, csv_path, table = write_table(
                out_dir, name, list(table_rows[0]), table_rows, title=title, command=command
            )
            files += [md, csv_path]
            tables.append(f"### {title}\n\n{table}")
        text = comparison(rows)
        summary_md = out_dir / "summary.md"
        summary_md.write_text(
            f"# Surface backend beside the fabric backend\n\nMade by `{command}`.\n\n{text}\n"
        )
        files += [summary_md, validation_figure(rows, out_dir / "surface-validation.png")]
        return ExperimentReport(self.name, "\n\n".join(tables), files, text)


EXPERIMENT = SurfaceValidation()

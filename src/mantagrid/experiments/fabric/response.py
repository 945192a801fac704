"""``fabric-response``: passive objects on M2 against the amplitude of M0's tilt."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mantagrid.experiments.fabric.measures import response
from mantagrid.experiments.fabric.sheets import (
    sheet_fingerprint,
    sheet_label,
    sheet_params,
    sheet_platform,
)
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext, experiment_command
from mantagrid.experiments.tables import markdown_table, write_table
from mantagrid.experiments.trials import Trial
from mantagrid.layout import Layout

AMPLITUDES_M = (0.02, 0.04, 0.06, 0.08, 0.10)
OBJECTS = ("sphere", "puck")
SHEETS = (("taut", None), ("draped", 4), ("draped", None), ("draped", 16))
"""The old sheet, the draped one at 4 cells per module (the calibration's), at its default
resolution, and at 16."""
QUICK_SHEETS = (("taut", None), ("draped", 4))
QUICK_AMPLITUDES_M = (0.04, 0.08)


class FabricResponse:
    """RMSE_xy of a passive object on M2 while M0 tilts about its M0|M2 boundary."""

    name = "fabric-response"

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        sheets = QUICK_SHEETS if options.quick else SHEETS
        amplitudes = QUICK_AMPLITUDES_M if options.quick else AMPLITUDES_M
        objects = ("sphere",) if options.quick else OBJECTS
        trials = []
        for sheet, cells in sheets:
            params = sheet_params(sheet, cells)
            for obj in objects:
                for a in amplitudes:
                    key = f"{params['sheet']}-n{params['cells']}-{obj}-a{a:.2f}"
                    trial_params = {**params, "object": obj, "amplitude_m": a}
                    trials.append(Trial(key, trial_params, 0, sheet_fingerprint(params)))
        return trials

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        layout = Layout(2, 2)
        with sheet_platform(trial.params, layout) as platform:
            measured = response(
                platform, layout, trial.params["object"], float(trial.params["amplitude_m"])
            )
        return {**trial.params, "label": sheet_label(trial.params), **measured}

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        from mantagrid.experiments.fabric.figures import response_figure

        columns = ["object", "label", "amplitude_m", "rmse", "d_max", "d_final", "left_module"]
        ordered = sorted(rows, key=lambda r: (r["object"], r["label"], r["amplitude_m"]))
        notes = (
            "2x2; the passive object rests at M2's centre; A0, A1 move by +a sin(2 pi t / 4 s) "
            "and A3, A4 by -a sin(...) for 12 s after a 2 s level settle. RMSE_xy, d_max, "
            "d_final (m) against the settled start, from the simulator's truth. `left_module`: "
            "the object ended outside M2. The paper's hardware shows graded displacements "
            "(3 to 22 cm RMSE_xy in its Table II), not a threshold."
        )
        md, csv_path, _ = write_table(
            context.out_dir,
            "response",
            columns,
            ordered,
            title="The fabric's response: a passive object on M2 against M0's tilt",
            notes=notes,
            command=context.command,
        )
        figure = response_figure(rows, context.out_dir / "response.png")
        pivot = response_pivot(rows)
        md.write_text(md.read_text() + "\n## RMSE_xy (mm) against the amplitude\n\n" + pivot + "\n")
        return ExperimentReport(self.name, pivot, [md, csv_path, figure], notes)


def response_pivot(rows: list[dict[str, Any]]) -> str:
    """RMSE_xy in mm: one line per object and sheet, one column per amplitude (``lost``
    where the object left the platform, ``(left M2)`` where it ended outside M2)."""
    amplitudes = sorted({float(r["amplitude_m"]) for r in rows})
    columns = ["object, sheet", *(f"a = {a:.2f} m" for a in amplitudes)]
    lines = []
    for obj, label in sorted({(str(r["object"]), str(r["label"])) for r in rows}):
        line: dict[str, Any] = {"object, sheet": f"{obj}, {label}"}
        for r in rows:
            if r["object"] == obj and r["label"] == label:
                cell = f"{1000 * float(r['rmse']):.1f}"
                if r.get("lost"):
                    cell += " (lost)"
                elif r.get("left_module"):
                    cell += " (left M2)"
                line[f"a = {float(r['amplitude_m']):.2f} m"] = cell
        lines.append(line)
    return markdown_table(columns, lines)


RESPONSE = FabricResponse()

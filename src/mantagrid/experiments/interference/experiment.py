"""The interference experiment: trials, one trial, the report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mantagrid.errors import ExperimentError
from mantagrid.experiments.interference.comparison import comparison
from mantagrid.experiments.interference.figures import (
    attenuation_figure,
    bars_figure,
    grid3_figure,
)
from mantagrid.experiments.interference.metrics import summarise
from mantagrid.experiments.interference.scenarios import (
    BEYOND_REPEATS,
    GRIDS,
    NAME,
    QUICK_SCENARIOS,
    REPEATS,
    SCENARIOS,
    STRATEGY_CHOICES,
    definition,
)
from mantagrid.experiments.interference.tables import (
    SUMMARY_COLUMNS,
    TABLE_TWO_COLUMNS,
    beyond_summary,
    display,
    table_two,
)
from mantagrid.experiments.interference.trial import run_trial
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext, experiment_command
from mantagrid.experiments.tables import write_table
from mantagrid.experiments.trials import Trial, on_options_backend


class Interference:
    """A passive object beside manipulation on a neighbouring module (see the package)."""

    name = NAME

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        """2x2 by default (plus 3x3 and 1x4 without ``--quick``); ``--grid`` picks one grid."""
        if options.grid is not None and options.grid not in GRIDS:
            raise ExperimentError(
                f"the {NAME} experiment has scenarios on {', '.join(GRIDS)}, not {options.grid}"
            )
        grids = [options.grid] if options.grid else (["2x2"] if options.quick else list(GRIDS))
        out = []
        for scenario in SCENARIOS.values():
            if scenario.grid not in grids:
                continue
            if options.quick and scenario.key not in QUICK_SCENARIOS:
                continue
            objects = ("sphere",) if options.quick else scenario.objects
            strategies = (
                [s for s in scenario.strategies if s != "half-mirror"]
                if options.quick
                else scenario.strategies
            )
            for obj in objects:
                for label in strategies:
                    repeats = REPEATS if scenario.grid == "2x2" else BEYOND_REPEATS
                    repeats = min(repeats, options.repeats or repeats)
                    for seed in range(1 if options.quick else repeats):
                        out.append(
                            Trial(
                                f"{scenario.key}-{obj}-{label}-s{seed}",
                                {"scenario": scenario.key, "object": obj, "strategy": label},
                                seed,
                                definition(scenario, STRATEGY_CHOICES[label]),
                            )
                        )
        return on_options_backend(out, options)

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        return run_trial(trial, runs_dir)

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        paper_rows = [r for r in rows if r["grid"] == "2x2"]
        summary = summarise(paper_rows) if paper_rows else []
        files: list[Path] = []
        text: list[str] = []
        if summary:
            text.append(_paper_tables(paper_rows, summary, context, files))
        beyond = beyond_summary([r for r in rows if r["grid"] != "2x2"])
        if beyond:
            text.append(_beyond_tables(beyond, context, files))
        return ExperimentReport(self.name, "\n\n".join(text), files, comparison(summary))


NOTES = (
    "Displacement of the passive object from its start, metres, mean over repeats "
    "(RMSE_xy = sqrt(mean d^2) over the manipulation, d_max, d_fin at its end); "
    "lost = left its module in k of n repeats; delta = % RMSE reduction against none "
    "(— where none stays under 0.1 mm). "
    "paper_*: Table II (hardware). comp: the paper's strategy, applied to the passive "
    "object's module; level: ours, on every neighbour of the active module."
)
BAR_FIGURES = (
    ("target", ("target_adjacent", "target_diagonal"), "Target reaching"),
    (
        "target-far",
        ("target_adjacent_far", "target_diagonal_far"),
        "Target reaching, far tour (waypoints 0.18 m from the centre)",
    ),
    ("passing", ("passing_perpendicular", "passing_opposite"), "Object passing"),
    (
        "passing-strong",
        ("passing_perpendicular_h0.10", "passing_opposite_h0.15"),
        "Object passing, larger slopes (h_raise 0.10 m perpendicular, 0.15 m opposite)",
    ),
)


def _paper_tables(
    paper_rows: list[dict[str, Any]],
    summary: list[dict[str, Any]],
    context: ReportContext,
    files: list[Path],
) -> str:
    """Table II, every strategy, and the bar charts (2x2); returns Table II's markdown."""
    out_dir, command = context.out_dir, context.command
    md, csv_path, table = write_table(
        out_dir,
        "table2",
        TABLE_TWO_COLUMNS,
        display(table_two(summary)),
        title="Interference on a neighbouring module's object (Table II layout)",
        notes=NOTES,
        command=command,
    )
    md2, csv2, _ = write_table(
        out_dir,
        "strategies",
        SUMMARY_COLUMNS,
        display(summary),
        title="Interference: every scenario, object and strategy",
        notes=NOTES,
        command=command,
    )
    files += [md, csv_path, md2, csv2]
    for name, keys, title in BAR_FIGURES:
        figure = bars_figure(paper_rows, summary, keys, out_dir / f"influence-{name}.png", title)
        if figure is not None:
            files.append(figure)
    return table


def _beyond_tables(beyond: list[dict[str, Any]], context: ReportContext, files: list[Path]) -> str:
    """3x3 and attenuation: the table and its figures; returns the table's markdown."""
    out_dir = context.out_dir
    md3, csv3, table3 = write_table(
        out_dir,
        "beyond",
        SUMMARY_COLUMNS,
        display(beyond),
        title="Interference beyond 2x2: 3x3 centre module, attenuation on 1x4",
        notes="distance: modules (Chebyshev) between the passive object's module and the "
        "nearest active one.",
        command=context.command,
    )
    files += [md3, csv3]
    for figure in (
        grid3_figure(beyond, out_dir / "grid3x3.png"),
        attenuation_figure(beyond, out_dir / "attenuation.png"),
    ):
        if figure is not None:
            files.append(figure)
    return table3


EXPERIMENT = Interference()

"""The directional-passing experiment: trials, one trial, the report."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from mantagrid.experiments.directional.figure import directional_figure
from mantagrid.experiments.episodes import leg_summary, simulate_reach_sequence
from mantagrid.experiments.options import ExperimentOptions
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

OBJECTS = ("sphere", "cube", "egg")
DIRECTIONS = ("center", "left", "right")
SQUARE = (2, 3, 1, 0)  # after the start in M0: M0 -> M2 -> M3 -> M1 -> M0
CYCLES = 2
COLUMNS = [
    "object",
    "mode",
    "direction",
    "success",
    "crossings",
    "square_side_m",
    "retries",
    "outcome",
]


class Directional:
    """The square M0→M2→M3→M1→M0 with center, left and right passing (see the package)."""

    name = "directional"

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        objects = ("sphere",) if options.quick else OBJECTS
        mode = options.mode or "timed"
        cycles = 1 if options.quick else CYCLES
        return on_options_backend(
            [
                Trial(
                    f"{mode}-{obj}-{d}",
                    {"mode": mode, "object": obj, "direction": d, "cycles": cycles},
                    0,
                    # a row of one cycle (--quick) is not a row of two under the same key
                    "" if cycles == CYCLES else f"cycles-{cycles}",
                )
                for obj in objects
                for d in DIRECTIONS
            ],
            options,
            tuned=True,
        )

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        layout = Layout.from_grid("2x2")
        cycles = int(trial.params["cycles"])
        targets = [layout.module_center(m) for _ in range(cycles) for m in SQUARE]
        run = simulate_reach_sequence(
            grid="2x2",
            object_name=trial.params["object"],
            start=layout.module_center(0),
            targets=targets,
            config=trial_reach_config(
                trial, mode=trial.params["mode"], direction=trial.params["direction"]
            ),
            seed=trial.seed,
            runs_dir=runs_dir,
            name=f"{self.name}-{trial.key}",
            backend=trial_backend(trial),
            backend_options=trial_backend_options(trial),
        )
        a4 = layout.actuator_xy(4)
        distances = [math.hypot(c.x - a4[0], c.y - a4[1]) for c in run.crossings]
        return {
            **trial.params,
            **leg_summary(run.results, len(targets)),
            "crossings": len(run.crossings),
            "mean_crossing_distance_m": mean(distances),
            "square_side_m": None if not distances else 2 * (mean(distances) or 0.0),
            "run_dir": str(run.run_dir),
            "track": run.track[:, 1:].round(4).tolist(),
        }

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        ref = paper_reference()["experiments"]["directional"]
        notes = (
            f"Paper (2x2 hardware): {ref['claim']}. Raising A4 gives the larger square, raising "
            "the outer actuator the smaller one (our `right` and `left` on this anticlockwise "
            "square). Square side: twice the mean distance from A4 of the boundary crossings."
        )
        md, csv_path, table = write_table(
            context.out_dir,
            "summary",
            COLUMNS,
            rows,
            title="Directional passing on the square M0→M2→M3→M1: square sizes",
            notes=notes,
            command=context.command,
        )
        figure = directional_figure(rows, OBJECTS, context.out_dir / "directional.png")
        return ExperimentReport(self.name, table, [md, csv_path, figure], notes)


EXPERIMENT = Directional()

"""Directional passing (paper §IV-B, Fig. 5): the square M0→M2→M3→M1→M0, two cycles, with
center, left and right passing, for the sphere, the cube and the egg.

Size of a traced square (our definition): every boundary crossing the tracker sees is a
point on the shared edge of two modules; its distance from the central actuator A4 is the
half side of the square traced there. The table gives twice the mean distance over the
crossings of a run. A perfect centre pass gives 0.5 m (one pitch); ``left`` crosses nearer A4
(the paper's small square), ``right`` farther (the large square).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from mantagrid.experiments.base import (
    ExperimentOptions,
    ExperimentReport,
    Trial,
    command_line,
    mean,
    on_backend,
    paper_reference,
    run_trials,
    trial_backend,
    write_table,
)
from mantagrid.experiments.simulate import leg_summary, simulate_reach_sequence
from mantagrid.layout import Layout
from mantagrid.runtime.reach import ReachConfig

NAME = "directional"
OBJECTS = ("sphere", "cube", "egg")
DIRECTIONS = ("center", "left", "right")
SQUARE = (2, 3, 1, 0)  # after the start in M0: M0 -> M2 -> M3 -> M1 -> M0
CYCLES = 2


def trials(options: ExperimentOptions) -> list[Trial]:
    objects = ("sphere",) if options.quick else OBJECTS
    mode = options.mode or "timed"
    return on_backend(
        [
            Trial(
                f"{mode}-{obj}-{d}",
                {
                    "mode": mode,
                    "object": obj,
                    "direction": d,
                    "cycles": 1 if options.quick else CYCLES,
                },
                0,
            )
            for obj in objects
            for d in DIRECTIONS
        ],
        options.backend,
    )


def run_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    layout = Layout.from_grid("2x2")
    cycles = int(trial.params["cycles"])
    targets = [layout.module_center(m) for _ in range(cycles) for m in SQUARE]
    run = simulate_reach_sequence(
        grid="2x2",
        object_name=trial.params["object"],
        start=layout.module_center(0),
        targets=targets,
        config=ReachConfig(mode=trial.params["mode"], direction=trial.params["direction"]),
        seed=trial.seed,
        runs_dir=runs_dir,
        name=f"{NAME}-{trial.key}",
        backend=trial_backend(trial),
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


def run(options: ExperimentOptions) -> ExperimentReport:
    rows = run_trials(
        trials(options),
        run_trial,
        options.out_dir,
        jobs=options.jobs,
        show_progress=options.show_progress,
        description=NAME,
    )
    ref = paper_reference()["experiments"]["directional"]
    columns = [
        "object",
        "mode",
        "direction",
        "success",
        "crossings",
        "square_side_m",
        "retries",
        "outcome",
    ]
    command = command_line(NAME, options)
    notes = (
        f"Paper (2x2 hardware): {ref['claim']}. Raising A4 gives the larger square, raising "
        "the outer actuator the smaller one (our `right` and `left` on this anticlockwise "
        "square). Square side: twice the mean distance from A4 of the boundary crossings."
    )
    md, csv_path, table = write_table(
        options.out_dir,
        "summary",
        columns,
        rows,
        title="Directional passing on the square M0→M2→M3→M1: square sizes",
        notes=notes,
        command=command,
    )
    figure = _figure(rows, options.out_dir / "directional.png")
    return ExperimentReport(NAME, table, [md, csv_path, figure], notes)


def _figure(rows: list[dict[str, Any]], path: Path) -> Path:

    from mantagrid.plotting import draw_layout, figure_grid, save_figure

    layout = Layout.from_grid("2x2")
    objects = [o for o in OBJECTS if any(r["object"] == o for r in rows)]
    colour = {"center": "tab:blue", "left": "tab:purple", "right": "tab:orange"}
    fig, axes = figure_grid(1, len(objects), (3.8 * len(objects), 3.9))
    for ax, obj in zip(axes[0], objects, strict=True):
        draw_layout(ax, layout)
        for row in (r for r in rows if r["object"] == obj):
            if row["track"]:
                xs, ys = zip(*row["track"], strict=True)
                ax.plot(
                    xs,
                    ys,
                    color=colour[row["direction"]],
                    linewidth=1.0,
                    label=f"{row['direction']} ({row['square_side_m'] or 0:.2f} m)",
                )
        ax.set_xlim(-0.62, 0.62)
        ax.set_ylim(-0.62, 0.62)
        ax.set_aspect("equal")
        ax.set_title(f"{obj}: center / left (small) / right (large)", fontsize=8)
        ax.legend(fontsize=6, loc="lower left", frameon=False)
    return save_figure(fig, path, dpi=130)

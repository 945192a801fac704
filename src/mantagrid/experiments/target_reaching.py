"""Target reaching (paper §IV-C): each object from a start in one module to a target in
another, within 0.03 m, on 2x2 and 3x3, in the timed and the closed-loop passing modes.

Start and target: 2x2 from (-0.30, 0.20) in M0 to (0.20, -0.30) in M3 (two transfers); 3x3
from (-0.55, 0.45) in M0 to (0.05, -0.05) in M4, the centre module (two transfers), so the
last hop and the positioning happen on a module with four neighbours.
"""

from __future__ import annotations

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
from mantagrid.runtime.reach import ReachConfig

NAME = "target-reaching"
OBJECTS = ("sphere", "cube", "puck", "apple", "cylinder", "egg", "dice")
TASKS: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "2x2": ((-0.30, 0.20), (0.20, -0.30)),
    "3x3": ((-0.55, 0.45), (0.05, -0.05)),
}
MODES = ("timed", "closed-loop")


def trials(options: ExperimentOptions) -> list[Trial]:
    objects = ("sphere", "puck") if options.quick else OBJECTS
    grids = [options.grid] if options.grid else (["2x2"] if options.quick else list(TASKS))
    modes = [options.mode] if options.mode else list(MODES)
    out = []
    for grid in grids:
        for mode in modes:
            for obj in objects:
                out.append(
                    Trial(f"{grid}-{mode}-{obj}", {"grid": grid, "mode": mode, "object": obj}, 0)
                )
    return on_backend(out, options.backend)


def task_for(grid: str) -> tuple[tuple[float, float], tuple[float, float]]:
    if grid in TASKS:
        return TASKS[grid]
    from mantagrid.layout import Layout

    layout = Layout.from_grid(grid)
    sx, sy = layout.module_center(0)
    tx, ty = layout.module_center(layout.n_modules - 1)
    return (sx - 0.05, sy - 0.05), (tx + 0.05, ty - 0.05)


def run_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    grid, mode, obj = trial.params["grid"], trial.params["mode"], trial.params["object"]
    start, target = task_for(grid)
    run = simulate_reach_sequence(
        grid=grid,
        object_name=obj,
        start=start,
        targets=[target],
        config=ReachConfig(mode=mode),
        seed=trial.seed,
        runs_dir=runs_dir,
        name=f"{NAME}-{trial.key}",
        backend=trial_backend(trial),
    )
    return {
        **trial.params,
        **leg_summary(run.results, 1),
        "run_dir": str(run.run_dir),
        "track": run.track[:, 1:].round(4).tolist(),
        "start": list(start),
        "target": list(target),
    }


def run(options: ExperimentOptions) -> ExperimentReport:
    out_dir = options.out_dir
    rows = run_trials(
        trials(options),
        run_trial,
        out_dir,
        jobs=options.jobs,
        show_progress=options.show_progress,
        description=NAME,
    )
    columns = [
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
    ref = paper_reference()["experiments"]["target_reaching"]
    notes = (
        f"Paper (2x2 hardware): {ref['success']} of {len(ref['objects'])} objects reach the "
        f"{ref['threshold_m']} m threshold, mean error < {ref['mean_error_m']['max']} m. "
        "Final error: distance from the target when the task ended (reached = within the "
        "threshold for 1 s at under 5 cm/s)."
    )
    command = command_line(NAME, options)
    md, csv_path, table = write_table(
        out_dir, "trials", columns, rows, title="Target reaching: every trial", command=command
    )
    md2, csv2, summary_table = write_table(
        out_dir,
        "summary",
        [
            "grid",
            "mode",
            "objects",
            "reached",
            "success_rate",
            "mean_error_reached_m",
            "mean_time_reached_s",
        ],
        summary,
        title="Target reaching: summary beside the paper",
        notes=notes,
        command=command,
    )
    figure = _figure(rows, out_dir / "target-reaching.png")
    return ExperimentReport(
        NAME, summary_table + "\n\n" + table, [md, csv_path, md2, csv2, figure], notes
    )


def _figure(rows: list[dict[str, Any]], path: Path) -> Path:
    """One panel per (grid, mode): every object's track, start, target and threshold."""
    from matplotlib import colormaps
    from matplotlib.patches import Circle

    from mantagrid.layout import Layout
    from mantagrid.plotting import draw_layout, figure_grid, save_figure

    groups = sorted({(r["grid"], r["mode"]) for r in rows})
    fig, axes = figure_grid(1, len(groups), (4.2 * len(groups), 4.4))
    colours = colormaps["tab10"]
    for ax, (grid, mode) in zip(axes[0], groups, strict=True):
        layout = Layout.from_grid(grid)
        draw_layout(ax, layout)
        for i, row in enumerate(r for r in rows if r["grid"] == grid and r["mode"] == mode):
            track = row["track"]
            colour = colours(i % 10)
            if track:
                xs, ys = zip(*track, strict=True)
                style = "-" if row["success"] else ":"
                ax.plot(xs, ys, style, color=colour, linewidth=1.2, label=row["object"])
            ax.plot(*row["start"], "o", color=colour, markersize=4)
        target = next(r["target"] for r in rows if r["grid"] == grid)
        ax.plot(*target, "*", color="red", markersize=10, markeredgecolor="black")
        ax.add_patch(Circle(target, 0.03, fill=False, edgecolor="red", linestyle="--"))
        half_w, half_h = layout.width_m / 2 + 0.12, layout.height_m / 2 + 0.12
        ax.set_xlim(-half_w, half_w)
        ax.set_ylim(-half_h, half_h)
        ax.set_aspect("equal")
        ax.set_title(f"{grid}, {mode} (dotted: not reached)", fontsize=9)
        ax.legend(fontsize=6, loc="lower left", frameon=False)
    return save_figure(fig, path, dpi=130)

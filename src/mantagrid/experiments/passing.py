"""Object passing (paper §IV-A, Fig. 4): each object from the centre of M0 to M2 and back,
three trials; the repeatability of the path.

Positional deviation (our definition; the paper reports it "within 0.03 m" without one):
each leg's tracked path (M0→M2, then M2→M0) is resampled at 50 points equally spaced in arc
length; the mean path over the trials is taken point by point; the deviation of a trial is
the mean distance of its points from the mean path; the table gives the mean over trials and
legs. Trials differ by the seed of the controller's dither.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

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

NAME = "passing"
OBJECTS = ("apple", "sphere", "dice", "puck", "cylinder", "cube")
TRIALS = 3
SAMPLES = 50


def trials(options: ExperimentOptions) -> list[Trial]:
    objects = ("sphere", "puck") if options.quick else OBJECTS
    n = 2 if options.quick else TRIALS
    mode = options.mode or "timed"
    grid = options.grid or "2x2"
    return on_backend(
        [
            Trial(f"{grid}-{mode}-{obj}-{k}", {"grid": grid, "mode": mode, "object": obj}, seed=k)
            for obj in objects
            for k in range(n)
        ],
        options.backend,
    )


def run_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    grid, mode, obj = trial.params["grid"], trial.params["mode"], trial.params["object"]
    layout = Layout.from_grid(grid)
    m0, m2 = layout.module_center(0), layout.module_center(layout.cols)
    run = simulate_reach_sequence(
        grid=grid,
        object_name=obj,
        start=m0,
        targets=[m2, m0],
        config=ReachConfig(mode=mode),
        seed=trial.seed,
        runs_dir=runs_dir,
        name=f"{NAME}-{trial.key}",
        backend=trial_backend(trial),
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


def resample(path: np.ndarray, n: int = SAMPLES) -> np.ndarray | None:
    """``n`` points equally spaced in arc length along ``path`` (None if it has no length)."""
    if path.shape[0] < 2:
        return None
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    if s[-1] <= 1e-9:
        return None
    u = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(u, s, path[:, 0]), np.interp(u, s, path[:, 1])])


def positional_deviation(paths: list[np.ndarray]) -> float | None:
    """Mean distance of resampled paths from their point-by-point mean path."""
    sampled = [p for p in (resample(path) for path in paths) if p is not None]
    if len(sampled) < 2:
        return None
    stack = np.stack(sampled)
    centre = stack.mean(axis=0)
    return float(np.linalg.norm(stack - centre, axis=2).mean())


def run(options: ExperimentOptions) -> ExperimentReport:
    rows = run_trials(
        trials(options),
        run_trial,
        options.out_dir,
        jobs=options.jobs,
        show_progress=options.show_progress,
        description=NAME,
    )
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
    command = command_line(NAME, options)
    notes = (
        "Paper (2x2 hardware): mean positional deviation across trials within "
        f"{ref['mean_positional_deviation_m']['max']} m for every object. "
        "Deviation: see the module docstring (arc-length resampling, distance from the mean "
        "path, over trials whose two legs both reached). Paper's notes: " + ref["notes"] + "."
    )
    md, csv_path, table = write_table(
        options.out_dir,
        "summary",
        list(summary[0]) if summary else ["object"],
        summary,
        title="Object passing M0 → M2 → M0: repeatability beside the paper",
        notes=notes,
        command=command,
    )
    figure = _figure(rows, options.out_dir / "passing.png")
    return ExperimentReport(NAME, table, [md, csv_path, figure], notes)


def _figure(rows: list[dict[str, Any]], path: Path) -> Path:
    from matplotlib import colormaps

    from mantagrid.plotting import draw_layout, figure_grid, save_figure

    objects = [o for o in OBJECTS if any(r["object"] == o for r in rows)]
    cols = min(3, len(objects))
    nrows = (len(objects) + cols - 1) // cols
    fig, axes = figure_grid(nrows, cols, (3.4 * cols, 3.4 * nrows))
    layout = Layout.from_grid(rows[0]["grid"])
    colours = colormaps["tab10"]
    for ax in axes.flat[len(objects) :]:
        ax.axis("off")
    for ax, obj in zip(axes.flat, objects, strict=False):
        draw_layout(ax, layout)
        for k, row in enumerate(r for r in rows if r["object"] == obj):
            for leg, style in ((0, "-"), (1, "--")):
                pts = row["legs"][leg]
                if pts:
                    xs, ys = zip(*pts, strict=True)
                    ax.plot(xs, ys, style, color=colours(k), linewidth=1.0)
        half = layout.width_m / 2 + 0.12
        ax.set_xlim(-half, half)
        ax.set_ylim(-layout.height_m / 2 - 0.12, layout.height_m / 2 + 0.12)
        ax.set_aspect("equal")
        ax.set_title(f"{obj} (solid M0→M2, dashed back)", fontsize=8)
    return save_figure(fig, path, dpi=130)

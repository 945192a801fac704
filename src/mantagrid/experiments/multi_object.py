"""Multi-object manipulation (paper §IV-D) and beyond: conflict-free plans executed in
parallel on one simulated platform.

Cases: the paper's 2x2 (a disk on M0 to a target in M3, a sphere on M3 to a target in M1);
3x3 with two spheres (the paper's simulation); beyond the paper, 4x4 with four objects and
6x6 with eight (starts and targets drawn at random, seeded, in distinct modules, 5 cm off
the module centres). Reported per object: success, final error; per case: makespan.
"""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

from mantagrid.experiments.base import (
    ExperimentOptions,
    ExperimentReport,
    Trial,
    command_line,
    on_backend,
    paper_reference,
    run_trials,
    trial_backend,
    write_table,
)
from mantagrid.layout import Layout
from mantagrid.objects import get_object, with_name
from mantagrid.platform.registry import create_platform
from mantagrid.runtime.multi_job import MultiJobOptions, run_multi_job
from mantagrid.runtime.parallel import ObjectTask
from mantagrid.runtime.reach import ReachConfig

NAME = "multi-object"
MIX = ("sphere", "puck", "cube", "egg")


def case_tasks(case: str) -> tuple[str, list[ObjectTask]]:
    """The grid and the tasks of a case."""
    if case == "2x2-paper":
        return "2x2", [
            ObjectTask(get_object("puck"), (-0.25, 0.25), (0.30, -0.20)),
            ObjectTask(get_object("sphere"), (0.25, -0.25), (0.20, 0.30)),
        ]
    if case == "3x3-two-spheres":
        sphere = get_object("sphere")
        return "3x3", [
            ObjectTask(with_name(sphere, "sphere-a"), (-0.50, 0.50), (0.55, 0.45)),
            ObjectTask(with_name(sphere, "sphere-b"), (0.50, -0.50), (-0.45, -0.55)),
        ]
    grid, count = {"4x4-four": ("4x4", 4), "6x6-eight": ("6x6", 8)}[case]
    layout = Layout.from_grid(grid)
    rng = random.Random(f"{case}")
    starts = rng.sample(range(layout.n_modules), count)
    targets = rng.sample(range(layout.n_modules), count)
    tasks = []
    for k, (s, t) in enumerate(zip(starts, targets, strict=True)):
        sx, sy = layout.module_center(s)
        tx, ty = layout.module_center(t)
        spec = with_name(get_object(MIX[k % len(MIX)]), f"{MIX[k % len(MIX)]}-{k}")
        tasks.append(ObjectTask(spec, (sx, sy), (tx + 0.05, ty - 0.05)))
    return grid, tasks


CASES = ("2x2-paper", "3x3-two-spheres", "4x4-four", "6x6-eight")
SEEDS = {"2x2-paper": 4, "3x3-two-spheres": 4}
"""The paper's cases run with several seeds (the controllers' dither): their outcome on the
fabric depends on it. The larger cases run once."""


def trials(options: ExperimentOptions) -> list[Trial]:
    cases: tuple[str, ...] = CASES[:2] if options.quick else CASES
    if options.grid:
        cases = tuple(c for c in CASES if c.startswith(options.grid))
    mode = options.mode or "closed-loop"
    return on_backend(
        [
            Trial(
                f"{case}-{mode}" + (f"-s{seed}" if seed else ""), {"case": case, "mode": mode}, seed
            )
            for case in cases
            for seed in range(1 if options.quick else SEEDS.get(case, 1))
        ],
        options.backend,
    )


def run_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    grid, tasks = case_tasks(trial.params["case"])
    layout = Layout.from_grid(grid)
    options = MultiJobOptions(
        tasks=tasks,
        config=ReachConfig(mode=trial.params["mode"], timeout_s=150.0),
        seed=trial.seed,
        runs_dir=runs_dir,
        name=f"{NAME}-{trial.key}",
        show_progress=False,
    )
    with create_platform(trial_backend(trial), layout) as platform:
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


def run(options: ExperimentOptions) -> ExperimentReport:
    rows = run_trials(
        trials(options),
        run_trial,
        options.out_dir,
        jobs=options.jobs,
        show_progress=options.show_progress,
        description=NAME,
    )
    per_object = [
        {"case": r["case"], "mode": r["mode"], "seed": r["seed"], **o, "makespan": r["makespan"]}
        for r in rows
        for o in r["per_object"]
    ]
    by_case = []
    for case in dict.fromkeys(r["case"] for r in rows):
        runs = [r for r in rows if r["case"] == case]
        by_case.append(
            {
                "case": case,
                "runs": len(runs),
                "all_reached": sum(r["reached"] == r["objects"] for r in runs),
                "objects_reached": sum(r["reached"] for r in runs),
                "objects": sum(r["objects"] for r in runs),
            }
        )
    ref = paper_reference()["experiments"]["multi_object"]
    command = command_line(NAME, options)
    notes = (
        f"Paper: 2x2 hardware {ref['hardware_2x2']['success']} objects reach within "
        f"{ref['hardware_2x2']['threshold_m']} m; 3x3 simulation with two spheres: "
        f"{ref['simulation_3x3']['success']}. Makespan: plan steps (one step = one pass or "
        "wait per object); figures: each run folder's trajectory.png."
    )
    md, csv_path, table = write_table(
        options.out_dir,
        "summary",
        ["case", "mode", "seed", "object", "success", "final_error_m", "outcome", "makespan"],
        per_object,
        title="Multi-object manipulation: every object's outcome",
        notes=notes,
        command=command,
    )
    md2, csv2, cases_table = write_table(
        options.out_dir,
        "cases",
        [
            "case",
            "seed",
            "grid",
            "objects",
            "reached",
            "makespan",
            "replans",
            "arbitrations",
            "time_s",
        ],
        rows,
        title="Multi-object manipulation: per run",
        command=command,
    )
    md3, csv3, seeds_table = write_table(
        options.out_dir,
        "seeds",
        ["case", "runs", "all_reached", "objects_reached", "objects"],
        by_case,
        title="Multi-object manipulation: runs (seeds) in which every object reached",
        command=command,
    )
    figures = []
    for row in rows:
        src = Path(row["run_dir"]) / "trajectory.png"
        if src.is_file():
            suffix = f"-s{row['seed']}" if row["seed"] else ""
            dst = options.out_dir / f"{row['case']}-{row['mode']}{suffix}.png"
            dst.write_bytes(src.read_bytes())
            figures.append(dst)
    return ExperimentReport(
        NAME,
        seeds_table + "\n\n" + cases_table + "\n\n" + table,
        [md, csv_path, md2, csv2, md3, csv3, *figures],
        notes,
    )

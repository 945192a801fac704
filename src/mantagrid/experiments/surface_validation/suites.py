"""One validation trial: a passing, reach or interference case on one backend."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mantagrid.experiments.episodes import leg_summary, simulate_reach_sequence
from mantagrid.experiments.interference.trial import run_trial as run_interference_trial
from mantagrid.experiments.surface_validation.cases import GRID
from mantagrid.experiments.target_reaching import EXPERIMENT as TARGET_REACHING
from mantagrid.experiments.trials import (
    BACKEND_TUNING,
    Trial,
    trial_backend_options,
    trial_reach_config,
)
from mantagrid.layout import Layout


def _sheet(trial: Trial) -> dict[str, Any]:
    """The fabric sheet the trial names, or its whole fabric config (none: the default), or
    the surface parameters the surface side runs."""
    keys = ("fabric", "fabric_config", "surface_config")
    return {k: trial.params[k] for k in keys if k in trial.params}


def _run_passing(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    layout = Layout.from_grid(GRID)
    dst = int(trial.params["dst"])
    run = simulate_reach_sequence(
        grid=GRID,
        object_name=trial.params["object"],
        start=layout.module_center(0),
        targets=[layout.module_center(dst)],
        config=trial_reach_config(trial, mode=trial.params["mode"]),
        seed=trial.seed,
        runs_dir=runs_dir,
        name=f"surface-validation-{trial.key}",
        backend=trial.params["backend"],
        backend_options=trial_backend_options(trial),
    )
    summary = leg_summary(run.results, 1)
    final = run.track[-1, 1:] if run.track.shape[0] else None
    module = None if final is None else layout.module_at(float(final[0]), float(final[1]))
    lost = summary["outcome"] in ("lost",) or module is None
    return {
        **summary,
        "final_module": "off" if lost else f"M{module}",
        "run_dir": str(run.run_dir),
    }


def _run_reach(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    inner = Trial(
        trial.key,
        {
            "grid": GRID,
            "mode": "closed-loop",
            "object": trial.params["object"],
            "backend": trial.params["backend"],
            BACKEND_TUNING: False,
            **_sheet(trial),
        },
        trial.seed,
    )
    row = TARGET_REACHING.run_trial(inner, runs_dir)
    return {k: row[k] for k in ("success", "outcome", "final_error_m", "time_s", "run_dir")}


def _run_interference(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    inner = Trial(
        trial.key,
        {
            "scenario": trial.params["scenario"],
            "object": trial.params["object"],
            "strategy": "none",
            "backend": trial.params["backend"],
            **_sheet(trial),
        },
        trial.seed,
    )
    row = run_interference_trial(inner, runs_dir)
    return {k: row[k] for k in ("rmse", "d_max", "d_final", "lost", "run_dir")}


SUITES: dict[str, Callable[[Trial, Path], dict[str, Any]]] = {
    "passing": _run_passing,
    "reach": _run_reach,
    "interference": _run_interference,
}


def run_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    start = time.perf_counter()
    row = SUITES[trial.params["suite"]](trial, runs_dir)
    return {**trial.params, **row, "wall_s": round(time.perf_counter() - start, 2)}

"""A trial's result row on disk: where it is, how it is made, written and read back.

Every executor (:mod:`mantagrid.experiments.executors`) makes a row with :func:`complete_row`
and stores it with :func:`store_row`, so a row is the same JSON whichever executor ran it.
Rows are written through a temporary file, so a row on disk is always complete.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mantagrid.experiments.trials import Trial

TrialFunction = Callable[[Trial, Path], dict[str, Any]]
"""``fn(trial, runs_dir) -> row``; picklable (it may run in a worker process or a Ray task)."""


def row_path(out_dir: Path, key: str) -> Path:
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in key)
    return out_dir / "rows" / f"{safe}.json"


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot store {type(value).__name__} in a result row")


def complete_row(fn: TrialFunction, trial: Trial, runs_dir: Path) -> dict[str, Any]:
    """Run ``trial`` (its run folders under ``runs_dir``) and return its row: the trial's
    key and seed, what ``fn`` returned, then its definition."""
    row = fn(trial, runs_dir)
    row = {"trial": trial.key, "seed": trial.seed, **row}
    if trial.definition:
        row["definition"] = trial.definition
    return row


def store_row(out_dir: Path, trial: Trial, row: dict[str, Any]) -> dict[str, Any]:
    """Write ``row`` as ``trial``'s row under ``out_dir/rows`` (atomically); return it."""
    path = row_path(out_dir, trial.key)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(row, indent=1, default=_json_default))
    os.replace(tmp, path)
    return row


def run_and_store(fn: TrialFunction, trial: Trial, out_dir: Path) -> dict[str, Any]:
    """Run ``trial`` with its run folders under ``out_dir/runs`` and store its row."""
    return store_row(out_dir, trial, complete_row(fn, trial, out_dir / "runs"))


def stored_row(out_dir: Path, trial: Trial) -> dict[str, Any] | None:
    """The row of ``trial`` stored under ``out_dir/rows`` (same seed and definition), or
    None: the trial runs (again) when the sweep runs."""
    path = row_path(out_dir, trial.key)
    if not path.is_file():
        return None
    stored: dict[str, Any] = json.loads(path.read_text())
    if stored.get("seed", trial.seed) != trial.seed:
        return None
    if stored.get("definition", "") != trial.definition:
        return None
    return stored

"""What every experiment shares: trials, a resumable runner, tables, the paper's values.

An experiment is a list of independent :class:`Trial` s, each a pure function of its
parameters and seed that returns one result row (a flat dict) and writes its own run folder.
:func:`run_trials` runs them (in parallel processes when ``jobs > 1``), shows progress, and
caches every row as JSON under ``<out>/rows/``: a sweep that was cut off resumes where it
stopped, and every number in a table can be traced to its row and re-run from it.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from mantagrid.errors import ExperimentError
from mantagrid.progress import NullProgress


@dataclass(frozen=True)
class Trial:
    """One independent run of an experiment."""

    key: str
    """Unique within the experiment; names the row file and the run folder."""
    params: Mapping[str, Any]
    seed: int = 0
    definition: str = ""
    """A fingerprint of what the params name (e.g. a hash of the scenario they select): a
    stored row made under another definition is stale and the trial runs again."""


@dataclass(frozen=True)
class ExperimentOptions:
    quick: bool = False
    grid: str | None = None
    out_dir: Path = Path("runs/experiments")
    jobs: int = 1
    show_progress: bool = True
    mode: str | None = None
    backend: str = "fabric"
    """The platform backend the trials run on (``fabric`` or ``surface``)."""
    extra: Mapping[str, Any] = field(default_factory=dict)


@dataclass
class ExperimentReport:
    """What an experiment produced: its table (markdown), files, and the comparison text."""

    name: str
    table_markdown: str
    files: list[Path]
    comparison: str = ""


TrialFunction = Callable[[Trial, Path], dict[str, Any]]

DEFAULT_BACKEND = "fabric"


def on_backend(trials: list[Trial], backend: str) -> list[Trial]:
    """The trials to run on ``backend``: on the default (fabric) backend they are unchanged;
    on another the key gets the backend's name in front and the params a ``backend``."""
    if backend in (DEFAULT_BACKEND, "sim"):
        return trials
    return [
        Trial(f"{backend}-{t.key}", {**t.params, "backend": backend}, t.seed, t.definition)
        for t in trials
    ]


def trial_backend(trial: Trial) -> str:
    return str(trial.params.get("backend", DEFAULT_BACKEND))


"""``fn(trial, runs_dir) -> row``; must be a module-level function (it may run in a worker)."""


def _row_path(out_dir: Path, key: str) -> Path:
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in key)
    return out_dir / "rows" / f"{safe}.json"


def _run_one(fn: TrialFunction, trial: Trial, out_dir: Path) -> dict[str, Any]:
    row = fn(trial, out_dir / "runs")
    row = {"trial": trial.key, "seed": trial.seed, **row}
    if trial.definition:
        row["definition"] = trial.definition
    path = _row_path(out_dir, trial.key)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(row, indent=1, default=_json_default))
    os.replace(tmp, path)
    return row


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot store {type(value).__name__} in a result row")


def run_trials(
    trials: Sequence[Trial],
    fn: TrialFunction,
    out_dir: Path,
    *,
    jobs: int = 1,
    show_progress: bool = True,
    description: str = "trials",
) -> list[dict[str, Any]]:
    """Run every trial not already stored under ``out_dir/rows`` (with the same seed and
    definition); return all rows in order."""
    keys = [t.key for t in trials]
    if len(set(keys)) != len(keys):
        raise ExperimentError("trial keys must be unique")
    if jobs < 1:
        raise ExperimentError(f"jobs must be >= 1, got {jobs}")
    out_dir.mkdir(parents=True, exist_ok=True)
    rows: dict[str, dict[str, Any]] = {}
    todo: list[Trial] = []
    for trial in trials:
        path = _row_path(out_dir, trial.key)
        stored = json.loads(path.read_text()) if path.is_file() else None
        if (
            stored is not None
            and stored.get("seed", trial.seed) == trial.seed
            and stored.get("definition", "") == trial.definition
        ):
            rows[trial.key] = stored
        else:
            todo.append(trial)
    progress_cm, advance = _progress(show_progress, len(trials), len(rows), description)
    with progress_cm:
        if jobs == 1 or len(todo) <= 1:
            for trial in todo:
                rows[trial.key] = _run_one(fn, trial, out_dir)
                advance(trial.key)
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futures = {pool.submit(_run_one, fn, t, out_dir): t for t in todo}
                for future in as_completed(futures):
                    trial = futures[future]
                    rows[trial.key] = future.result()
                    advance(trial.key)
    return [rows[k] for k in keys]


def _progress(
    show: bool, total: int, done: int, description: str
) -> tuple[Any, Callable[[str], None]]:
    if not show:
        return NullProgress(), lambda key: None
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    progress = Progress(
        TextColumn(f"[bold]{description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[last]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    task = progress.add_task(description, total=total, completed=done, last="")

    def advance(key: str) -> None:
        progress.update(task, advance=1, last=key)

    return progress, advance


# ---------------------------------------------------------------------------------- tables
def fmt(value: Any, digits: int = 3) -> str:
    """A table cell: numbers rounded, None as an em dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not math.isfinite(value):
            return "—"
        return f"{value:.{digits}f}"
    return str(value)


def markdown_table(columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    head = "| " + " | ".join(columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(fmt(row.get(c)) for c in columns) + " |" for row in rows]
    return "\n".join([head, rule, *body])


def write_table(
    out_dir: Path,
    name: str,
    columns: Sequence[str],
    rows: Sequence[Mapping[str, Any]],
    *,
    title: str,
    notes: str = "",
    command: str = "",
) -> tuple[Path, Path, str]:
    """Write ``<name>.md`` (title, command, table, notes) and ``<name>.csv``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    table = markdown_table(columns, rows)
    parts = [f"# {title}", ""]
    if command:
        parts += [f"Made by `{command}`.", ""]
    parts += [table, ""]
    if notes:
        parts += [notes.strip(), ""]
    md_path = out_dir / f"{name}.md"
    md_path.write_text("\n".join(parts))
    csv_path = out_dir / f"{name}.csv"
    with csv_path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_csv_cell(row.get(c)) for c in columns])
    return md_path, csv_path, table


def _csv_cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def paper_reference() -> dict[str, Any]:
    """The paper's reference values (``mantagrid/data/paper-reference.yaml``)."""
    text = resources.files("mantagrid").joinpath("data/paper-reference.yaml").read_text()
    data = yaml.safe_load(text)
    if not isinstance(data, dict):
        raise ExperimentError("paper-reference.yaml is not a mapping")
    return data


def command_line(name: str, options: ExperimentOptions) -> str:
    """The ``mantagrid experiment`` command that reproduces a table (without ``--out``)."""
    parts = ["mantagrid experiment", name]
    if options.quick:
        parts.append("--quick")
    if options.grid:
        parts.append(f"--grid {options.grid}")
    if options.mode:
        parts.append(f"--mode {options.mode}")
    if options.backend not in (DEFAULT_BACKEND, "sim"):
        parts.append(f"--backend {options.backend}")
    return " ".join(parts)


def mean(values: Sequence[float | None]) -> float | None:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return sum(finite) / len(finite) if finite else None

"""The one protocol every experiment implements, and what its report is."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from mantagrid.experiments.options import DEFAULT_BACKEND, DEFAULT_FABRIC, ExperimentOptions
from mantagrid.experiments.trials import Trial


@dataclass
class ExperimentReport:
    """What an experiment produced: its table (markdown), files, and the comparison text."""

    name: str
    table_markdown: str
    files: list[Path] = field(default_factory=list)
    comparison: str = ""


@dataclass(frozen=True)
class ReportContext:
    """Where a report goes and the command that reproduces it."""

    out_dir: Path
    options: ExperimentOptions
    command: str


class Experiment(Protocol):
    """An experiment: its trials, one trial, and the report of all its rows.

    ``run_trial`` must be a pure function of the trial (its parameters and seed) that
    writes its own run folder under ``runs_dir`` and returns one flat result row; it may run
    in a worker process. The runner (:func:`mantagrid.experiments.runner.run_experiment`)
    owns resuming, parallel jobs and progress; ``report`` writes tables and figures.
    """

    @property
    def name(self) -> str: ...

    def trials(self, options: ExperimentOptions) -> list[Trial]: ...

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]: ...

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport: ...

    def command(self, options: ExperimentOptions) -> str:
        """The command that reproduces the tables (without ``--out``)."""


def experiment_command(name: str, options: ExperimentOptions) -> str:
    """The ``mantagrid experiment`` command line that reproduces a table (without ``--out``)."""
    parts = ["mantagrid experiment", name]
    if options.quick:
        parts.append("--quick")
    if options.grid:
        parts.append(f"--grid {options.grid}")
    if options.mode:
        parts.append(f"--mode {options.mode}")
    if options.repeats:
        parts.append(f"--repeats {options.repeats}")
    if options.backend != DEFAULT_BACKEND:
        parts.append(f"--backend {options.backend}")
        if options.backend == "surface" and options.fabric != DEFAULT_FABRIC:
            parts.append(f"--fabric {options.fabric}")  # the surface fitted to that sheet
    elif options.fabric_config is not None:
        parts.append(f"--fabric-config {options.fabric_config}")
    elif options.fabric != DEFAULT_FABRIC:
        parts.append(f"--fabric {options.fabric}")
    if not options.backend_tuning:
        parts.append("--sheet-tuning")
    if options.draw_seed is not None:
        parts.append(f"--draw-seed {options.draw_seed}")
    return " ".join(parts)

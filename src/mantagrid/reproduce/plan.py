"""The parts of a reproduction: one experiment each, with its options, in ``OUT/<part>/``.

The full plan runs every experiment as ``docs/results/`` made it (``mantagrid experiment
NAME [--mode M]``). The quick plan runs subsets of the same trials (the same keys, seeds
and definitions, so a quick folder's rows are rows of the full run): the parts and trial
parameters in :data:`QUICK_SUBSETS`, chosen to finish in under 15 minutes on a 2-core
machine with ``--jobs 2``; claims whose rows are not in it are "not measured (quick)". The
directional parts start from the experiment's own ``--quick`` trials (one cycle of the
square), so their rows are not rows of the full run.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from mantagrid.configuration import validate
from mantagrid.errors import ConfigError
from mantagrid.experiments import get_experiment
from mantagrid.experiments.options import DEFAULT_FABRIC, ExperimentOptions
from mantagrid.experiments.protocol import Experiment, ExperimentReport, ReportContext
from mantagrid.experiments.trials import Trial

Keep = tuple[tuple[str, tuple[Any, ...]], ...]
"""A subset of trials: ``(param, allowed values)`` pairs; the param ``seed`` is the trial's."""


@dataclass(frozen=True)
class Part:
    """One experiment run of the reproduction, into ``OUT/<name>/``."""

    name: str
    experiment: str
    title: str
    options: Mapping[str, Any] = field(default_factory=dict)
    """ExperimentOptions fields beyond the run's own (``mode``, ``grid``)."""


PARTS: tuple[Part, ...] = (
    Part("passing-timed", "passing", "Object passing, timed (the paper's)", {"mode": "timed"}),
    Part(
        "passing-closed-loop",
        "passing",
        "Object passing, closed loop (ours)",
        {"mode": "closed-loop"},
    ),
    Part(
        "directional-timed",
        "directional",
        "Directional passing, timed (the paper's)",
        {"mode": "timed"},
    ),
    Part(
        "directional-closed-loop",
        "directional",
        "Directional passing, closed loop (ours)",
        {"mode": "closed-loop"},
    ),
    Part("target-reaching", "target-reaching", "Target reaching"),
    Part("multi-object", "multi-object", "Multi-object manipulation"),
    Part("interference", "interference", "Interference, every strategy"),
)


@dataclass(frozen=True)
class QuickSubset:
    """A part of the quick run: the trial parameters it keeps, whether it starts from the
    experiment's own ``--quick`` trials, and which trials run first."""

    keep: Keep = ()
    variant: bool = False
    """Start from the experiment's ``--quick`` trials (directional: one cycle of the
    square instead of two), not the full ones."""
    first: tuple[str, tuple[Any, ...]] | None = None
    """Run these first, in this order (the longest trials: a pool of workers idles less at
    the end of the part); the order changes no row."""


PAPER_INTERFERENCE = (
    "target_adjacent",
    "target_diagonal",
    "passing_perpendicular",
    "passing_opposite",
)
QUICK_SUBSETS: dict[str, QuickSubset] = {
    "passing-timed": QuickSubset(
        (("object", ("sphere", "puck")), ("seed", (0, 1))), first=("object", ("puck",))
    ),
    "passing-closed-loop": QuickSubset(
        (("object", ("sphere", "puck")), ("seed", (0, 1))), first=("object", ("puck",))
    ),
    "directional-timed": QuickSubset((("object", ("sphere",)),), variant=True),
    "directional-closed-loop": QuickSubset((("object", ("sphere",)),), variant=True),
    "target-reaching": QuickSubset(
        (("grid", ("2x2",)), ("mode", ("closed-loop",))),
        first=("object", ("cylinder", "puck", "cube", "dice")),
    ),
    "multi-object": QuickSubset((("case", ("2x2-paper",)), ("seed", (0,)))),
    "interference": QuickSubset(
        (
            ("scenario", PAPER_INTERFERENCE),
            ("strategy", ("none", "stabilise", "mirror", "full-mirror", "half-mirror")),
            ("seed", (0,)),
        ),
        first=("scenario", ("target_adjacent", "target_diagonal")),
    ),
}
"""The quick run, per part (parts not named do not run); 38 trials."""


def keeps(trial: Trial, keep: Keep) -> bool:
    """Whether ``trial`` is in the subset ``keep``."""
    for key, allowed in keep:
        value = trial.seed if key == "seed" else trial.params.get(key)
        if value not in allowed:
            return False
    return True


@dataclass(frozen=True)
class Subset:
    """An experiment restricted to the trials of a :class:`QuickSubset` (the quick run)."""

    inner: Experiment
    subset: QuickSubset
    label: str
    """The command that makes these rows (``mantagrid reproduce --quick --part ...``)."""

    @property
    def name(self) -> str:
        return self.inner.name

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        if self.subset.variant:
            options = options.model_copy(update={"quick": True})
        kept = [t for t in self.inner.trials(options) if keeps(t, self.subset.keep)]
        if self.subset.first is None:
            return kept
        key, order = self.subset.first

        def rank(trial: Trial) -> int:
            value = trial.params.get(key)
            return order.index(value) if value in order else len(order)

        return sorted(kept, key=rank)  # stable: the experiment's order otherwise

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        return self.inner.run_trial(trial, runs_dir)

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        return self.inner.report(rows, context)

    def command(self, options: ExperimentOptions) -> str:
        return self.label


@dataclass(frozen=True)
class RunSettings:
    """What the user asked of the whole reproduction."""

    out_dir: Path
    quick: bool = False
    jobs: int = 1
    backend: str = "fabric"
    fabric: str = DEFAULT_FABRIC
    fabric_config: Path | None = None
    show_progress: bool = True
    parts: tuple[str, ...] = ()
    """Only these parts (empty: all); the other parts' claims are not measured."""
    executor: str = "local"
    """Where trials run (``local`` or ``ray``); not part of :meth:`command`: rows and the
    report are the same whichever ran them."""
    address: str | None = None
    """``--executor ray``: the Ray cluster's address (None: a local instance)."""

    def command(self) -> str:
        """The ``mantagrid reproduce`` command line of these settings."""
        parts = ["mantagrid reproduce"]
        if self.quick:
            parts.append("--quick")
        if self.backend != "fabric":
            parts.append(f"--backend {self.backend}")
        elif self.fabric_config is not None:
            parts.append(f"--fabric-config {self.fabric_config}")
        elif self.fabric != DEFAULT_FABRIC:
            parts.append(f"--fabric {self.fabric}")
        parts += [f"--part {p}" for p in self.parts]
        parts += [f"--jobs {self.jobs}", f"--out {self.out_dir}"]
        return " ".join(parts)


@dataclass(frozen=True)
class PlannedPart:
    """A part ready to run: the experiment (or its quick subset) and its options."""

    part: Part
    experiment: Experiment
    options: ExperimentOptions

    @property
    def command(self) -> str:
        """The command that makes this part's rows into its folder."""
        base = self.experiment.command(self.options)
        if isinstance(self.experiment, Subset):
            return base
        return f"{base} --out {self.options.out_dir} --jobs {self.options.jobs}"


def part_options(part: Part, settings: RunSettings) -> ExperimentOptions:
    """The experiment options of ``part`` in a run with ``settings`` (ConfigError if bad)."""
    data = {
        "out_dir": settings.out_dir / part.name,
        "jobs": settings.jobs,
        "show_progress": settings.show_progress,
        "backend": settings.backend,
        "fabric": settings.fabric,
        "fabric_config": settings.fabric_config,
        "executor": settings.executor,
        "address": settings.address,
        **dict(part.options),
    }
    return validate(ExperimentOptions, data, "reproduce options")


def plan(settings: RunSettings) -> list[PlannedPart]:
    """The parts of the full or the quick reproduction, in the order they run."""
    names = [p.name for p in PARTS]
    unknown = [p for p in settings.parts if p not in names]
    if unknown:
        raise ConfigError(f"--part {unknown[0]}: no such part; the parts: {', '.join(names)}")
    out = []
    for part in PARTS:
        if settings.parts and part.name not in settings.parts:
            continue
        experiment = get_experiment(part.experiment)
        if settings.quick:
            if part.name not in QUICK_SUBSETS:
                continue
            label = replace(settings, parts=(part.name,)).command()
            experiment = Subset(experiment, QUICK_SUBSETS[part.name], label)
        out.append(PlannedPart(part, experiment, part_options(part, settings)))
    return out

"""The paper's experiments (and ours beyond it), each a package behind one protocol.

Each experiment (:class:`~mantagrid.experiments.protocol.Experiment`) says what its trials
are, runs one trial, and writes its report; :func:`~mantagrid.experiments.runner.run_experiment`
runs any of them (resumable rows, parallel jobs, progress). :data:`EXPERIMENTS` maps the
command-line name to ``module:attribute`` of the experiment object; a module is imported only
when its experiment runs. Shared parts: ``options`` (what a user asks), ``trials``,
``runner``, ``tables``, ``reference`` (the paper's values), ``episodes`` (reach tasks with a
run folder).

Imports: everything below ``experiments`` (runtime, recording, platform registry, pure
layers); nothing below imports ``experiments``.
"""

from __future__ import annotations

import importlib

from mantagrid.errors import ExperimentError
from mantagrid.experiments.protocol import Experiment

EXPERIMENTS: dict[str, str] = {
    "passing": "mantagrid.experiments.passing:EXPERIMENT",
    "directional": "mantagrid.experiments.directional:EXPERIMENT",
    "target-reaching": "mantagrid.experiments.target_reaching:EXPERIMENT",
    "multi-object": "mantagrid.experiments.multi_object:EXPERIMENT",
    "interference": "mantagrid.experiments.interference:EXPERIMENT",
    "surface-validation": "mantagrid.experiments.surface_validation:EXPERIMENT",
    "fabric-response": "mantagrid.experiments.fabric:RESPONSE",
    "fabric-convergence": "mantagrid.experiments.fabric:CONVERGENCE",
    "passing-schedules": "mantagrid.experiments.schedules:EXPERIMENT",
    "reach-suite": "mantagrid.experiments.reach_suite:EXPERIMENT",
}


def register_experiment(name: str, target: str) -> None:
    """Make ``mantagrid experiment NAME`` run the experiment object at ``module:attribute``."""
    if ":" not in target:
        raise ExperimentError(f"experiment target {target!r}: give it as module:attribute")
    EXPERIMENTS[name] = target


def get_experiment(name: str) -> Experiment:
    """The experiment called ``name``."""
    try:
        target = EXPERIMENTS[name]
    except KeyError:
        raise ExperimentError(
            f"unknown experiment {name!r}; available: {', '.join(sorted(EXPERIMENTS))}"
        ) from None
    module, _, attribute = target.partition(":")
    experiment: Experiment = getattr(importlib.import_module(module), attribute)
    return experiment

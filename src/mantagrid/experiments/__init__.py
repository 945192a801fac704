"""The paper's experiments (and ours beyond it), each a module with ``NAME`` and ``run``.

:data:`EXPERIMENTS` maps the command-line name to the module path; modules are imported
only when their experiment runs.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from mantagrid.errors import ExperimentError

EXPERIMENTS: dict[str, str] = {
    "passing": "mantagrid.experiments.passing",
    "directional": "mantagrid.experiments.directional",
    "target-reaching": "mantagrid.experiments.target_reaching",
    "multi-object": "mantagrid.experiments.multi_object",
    "interference": "mantagrid.experiments.interference",
    "surface-validation": "mantagrid.experiments.surface_validation",
}


def register_experiment(name: str, module: str) -> None:
    """Make ``mantagrid experiment NAME`` run ``module.run``."""
    EXPERIMENTS[name] = module


def experiment_module(name: str) -> ModuleType:
    try:
        path = EXPERIMENTS[name]
    except KeyError:
        raise ExperimentError(
            f"unknown experiment {name!r}; available: {', '.join(sorted(EXPERIMENTS))}"
        ) from None
    return importlib.import_module(path)

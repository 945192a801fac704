"""The validation cases: the same scenarios, keyed per backend."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mantagrid.experiments.interference.scenarios import SCENARIOS, STRATEGY_CHOICES, definition
from mantagrid.experiments.options import DEFAULT_FABRIC, ExperimentOptions
from mantagrid.experiments.trials import Trial, platform_fingerprint

NAME = "surface-validation"
GRID = "2x2"
BACKENDS = ("fabric", "surface")
OBJECTS = ("sphere", "egg", "apple", "dice", "cube", "puck", "cylinder")
PASS_DESTINATIONS = (1, 2)
PASS_MODES = ("closed-loop", "timed")
INTERFERENCE_SCENARIOS = (
    "target_adjacent",
    "target_diagonal",
    "passing_perpendicular",
    "passing_opposite",
)
INTERFERENCE_OBJECTS = ("sphere", "puck")
ERROR_AGREEMENT_M = 0.01
PASSING_AGREEMENT_TARGET = 0.9


def cases(options: ExperimentOptions) -> list[tuple[str, dict[str, Any]]]:
    """(case name, params) of every scenario, backend-independent."""
    out: list[tuple[str, dict[str, Any]]] = []
    objects = ("sphere", "puck") if options.quick else OBJECTS
    modes = ("closed-loop",) if options.quick else PASS_MODES
    destinations = (1,) if options.quick else PASS_DESTINATIONS
    for mode in modes:
        for dst in destinations:
            for obj in objects:
                out.append(
                    (
                        f"pass-{mode}-M0-M{dst}-{obj}",
                        {"suite": "passing", "mode": mode, "dst": dst, "object": obj},
                    )
                )
    for obj in ("sphere",) if options.quick else OBJECTS:
        out.append((f"reach-{obj}", {"suite": "reach", "object": obj}))
    scenarios = INTERFERENCE_SCENARIOS[:1] if options.quick else INTERFERENCE_SCENARIOS
    for scenario in scenarios:
        for obj in ("sphere",) if options.quick else INTERFERENCE_OBJECTS:
            out.append(
                (
                    f"interference-{scenario}-{obj}",
                    {"suite": "interference", "scenario": scenario, "object": obj},
                )
            )
    return out


def validation_trials(options: ExperimentOptions) -> list[Trial]:
    """Every case on both backends (the fabric with the ``--fabric`` sheet); a row made on
    other physics (another sheet, other defaults) runs again."""
    sheet = {} if options.fabric == DEFAULT_FABRIC else {"fabric": options.fabric}
    physics = {backend: platform_fingerprint(backend, options.fabric) for backend in BACKENDS}
    trials = []
    for case, params in cases(options):
        for backend in BACKENDS:
            extra = sheet if backend == "fabric" else {}
            label = "-".join([backend, *extra.values()])
            trials.append(
                Trial(
                    f"{label}-{case}",
                    {**params, "case": case, "backend": backend, **extra},
                    0,
                    "+".join(p for p in (_definition(params), physics[backend]) if p),
                )
            )
    return trials


def _definition(params: Mapping[str, Any]) -> str:
    """Interference cases change with their scenario (stored rows of an older one rerun)."""
    if params["suite"] != "interference":
        return ""
    scenario = SCENARIOS[params["scenario"]]
    return definition(scenario, STRATEGY_CHOICES["none"])

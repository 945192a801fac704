"""The validation cases: the same scenarios, keyed per backend."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mantagrid.experiments.interference.scenarios import SCENARIOS, STRATEGY_CHOICES, definition
from mantagrid.experiments.options import DEFAULT_FABRIC, ExperimentOptions
from mantagrid.experiments.trials import (
    BACKEND_TUNING,
    Trial,
    config_digest,
    platform_fingerprint,
    tuning_digest,
)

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
    """Every case on both backends (the fabric with the ``--fabric`` sheet or config; the
    surface with the parameters of that sheet, keyed ``surface-draped-`` for a draped one);
    a row made on other physics (another sheet, other defaults) runs again."""
    sheet, label, physics, draped = _fabric_side(options)
    surface_sheet: dict[str, Any] = {"fabric": "draped" if draped else "taut"}
    surface_label = "surface-draped" if draped else "surface"
    if options.surface_config is not None:  # the surface side runs these parameters
        from mantagrid.platform.surface.config import SurfaceConfig
        from mantagrid.surface.params import load_params

        data = load_params(options.surface_config).model_dump(mode="json")
        digest = config_digest(data)
        surface_sheet = {"surface_config": data}
        surface_label = f"surface-cfg-{digest}"
        stepping = SurfaceConfig().model_dump(mode="json")
        physics = {**physics, "surface": config_digest({"config": stepping, "params": data})}
    trials = []
    for case, params in cases(options):
        for backend in BACKENDS:
            extra = sheet if backend == "fabric" else surface_sheet
            prefix = label if backend == "fabric" else surface_label
            full = {**params, "case": case, "backend": backend, **extra, BACKEND_TUNING: False}
            parts = (_definition(params), physics[backend], tuning_digest(full))
            trials.append(Trial(f"{prefix}-{case}", full, 0, "+".join(p for p in parts if p)))
    return trials


def _fabric_side(
    options: ExperimentOptions,
) -> tuple[dict[str, Any], str, dict[str, str], bool]:
    """The fabric trials' extra params (the ``--fabric`` sheet or the ``--fabric-config``
    file's whole config), their key prefix, each backend's physics fingerprint, and whether
    the sheet is draped (the surface side then runs the parameters fitted to a draped
    sheet)."""
    physics = {backend: platform_fingerprint(backend, options.fabric) for backend in BACKENDS}
    if options.fabric_config is not None:
        from mantagrid.platform.fabric.config import load_config

        config = load_config(options.fabric_config)
        data = config.model_dump(mode="json")
        digest = config_digest(data)
        draped = config.fabric.kind == "draped"
        if draped:
            physics["surface"] = platform_fingerprint("surface", "draped")
        return (
            {"fabric_config": data},
            f"fabric-cfg-{digest}",
            {**physics, "fabric": digest},
            draped,
        )
    draped = options.fabric == "draped"
    if options.fabric == DEFAULT_FABRIC:
        return {}, "fabric", physics, draped
    return {"fabric": options.fabric}, f"fabric-{options.fabric}", physics, draped


def _definition(params: Mapping[str, Any]) -> str:
    """Interference cases change with their scenario (stored rows of an older one rerun)."""
    if params["suite"] != "interference":
        return ""
    scenario = SCENARIOS[params["scenario"]]
    return definition(scenario, STRATEGY_CHOICES["none"])

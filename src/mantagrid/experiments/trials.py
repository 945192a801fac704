"""Trials: the independent runs an experiment is made of."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mantagrid.experiments.options import DEFAULT_BACKEND, DEFAULT_FABRIC
from mantagrid.layout import Layout
from mantagrid.platform.base import Platform

if TYPE_CHECKING:
    from mantagrid.experiments.options import ExperimentOptions
    from mantagrid.runtime.reach_config import ReachConfig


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


def platform_fingerprint(backend: str, fabric: str = DEFAULT_FABRIC) -> str:
    """A hash of the physics a trial runs on (the backend's default config), so that rows
    made on other physics — another sheet, other defaults — are stale and run again."""
    if backend in (DEFAULT_BACKEND, "sim"):
        from mantagrid.platform.fabric.config import FabricPlatformConfig

        text = FabricPlatformConfig.for_sheet(fabric).model_dump_json()
    elif backend == "surface":
        from mantagrid.platform.surface.config import SurfaceConfig
        from mantagrid.surface.params import sheet_params

        params = sheet_params(fabric)
        text = SurfaceConfig().model_dump_json() + params.model_dump_json()
    else:
        text = backend
    return hashlib.sha1(text.encode()).hexdigest()[:10]


def config_digest(data: Mapping[str, Any]) -> str:
    """A short hash of a config given as plain data (keys sorted), to key and define rows."""
    return hashlib.sha1(json.dumps(data, sort_keys=True).encode()).hexdigest()[:10]


def _joined(*parts: str) -> str:
    return "+".join(p for p in parts if p)


def on_backend(
    trials: list[Trial],
    backend: str,
    fabric: str = DEFAULT_FABRIC,
    fabric_config: Path | None = None,
    *,
    tuned: bool = False,
    backend_tuning: bool = True,
) -> list[Trial]:
    """The trials to run on ``backend`` (with the ``fabric`` sheet, or the whole fabric
    config in the YAML file ``fabric_config``): the key gets the backend's name in front
    (``draped-`` for the draped sheet, ``cfg-<hash>-`` for a config file), the params a
    ``backend`` (a ``fabric``, a ``fabric_config`` mapping), the definition the physics'
    fingerprint (and, where ``tuned``, the hash of the sheet's control tuning: for
    experiments whose trials run the reach executor; ``backend_tuning=False`` runs them
    under the sheet's tuning alone, ``BACKEND_TUNING`` in their params)."""
    out = _on_backend(trials, backend, fabric, fabric_config)
    if not tuned:
        return out
    if not backend_tuning:
        out = [Trial(t.key, {**t.params, BACKEND_TUNING: False}, t.seed, t.definition) for t in out]
    return [
        Trial(t.key, t.params, t.seed, _joined(t.definition, tuning_digest(t.params))) for t in out
    ]


def on_options_backend(
    trials: list[Trial], options: ExperimentOptions, *, tuned: bool = False
) -> list[Trial]:
    """:func:`on_backend` with the backend, sheet, fabric config and backend tuning that an
    experiment run's ``options`` ask for."""
    return on_backend(
        trials,
        options.backend,
        options.fabric,
        options.fabric_config,
        tuned=tuned,
        backend_tuning=options.backend_tuning,
    )


def _on_backend(
    trials: list[Trial], backend: str, fabric: str, fabric_config: Path | None
) -> list[Trial]:
    prefix, extra = "", {}
    if backend == "surface" and fabric != DEFAULT_FABRIC:
        # the surface's parameters fitted to another sheet than the default's
        prefix, extra = f"{backend}-{fabric}-", {"backend": backend, "fabric": fabric}
    elif backend not in (DEFAULT_BACKEND, "sim"):
        prefix, extra = f"{backend}-", {"backend": backend}
    elif fabric_config is not None:
        from mantagrid.platform.fabric.config import load_config

        data = load_config(fabric_config).model_dump(mode="json")
        digest = config_digest(data)
        trials = [
            Trial(
                f"cfg-{digest}-{t.key}",
                {**t.params, "fabric_config": data},
                t.seed,
                _joined(t.definition, digest),
            )
            for t in trials
        ]
        return trials
    elif fabric != DEFAULT_FABRIC:
        prefix, extra = f"{fabric}-", {"fabric": fabric}
    physics = platform_fingerprint(backend, fabric)
    return [
        Trial(f"{prefix}{t.key}", {**t.params, **extra}, t.seed, _joined(t.definition, physics))
        for t in trials
    ]


def sheet_of(params: Mapping[str, Any]) -> str | None:
    """The sheet kind trial params run on (``taut``, ``draped``): the fabric's, or the one
    whose fitted parameters the surface backend runs (None without one, and off both)."""
    backend = str(params.get("backend", DEFAULT_BACKEND))
    if backend == "surface":
        surface = params.get("surface_config")
        if isinstance(surface, Mapping):  # the sheet its parameters stand for
            return "taut" if surface.get("slack_ratio") is None else "draped"
        return str(params.get("fabric", DEFAULT_FABRIC))
    if backend not in (DEFAULT_BACKEND, "sim"):
        return None
    config = params.get("fabric_config")
    if isinstance(config, Mapping):
        fabric = config.get("fabric")
        kind = fabric.get("kind") if isinstance(fabric, Mapping) else None
        return str(kind) if kind is not None else DEFAULT_FABRIC
    return str(params.get("fabric", DEFAULT_FABRIC))


BACKEND_TUNING = "backend_tuning"
"""Trial param: False runs a trial under its sheet's tuning alone, without its backend's
overlay (``runtime.tuning.BACKEND_TUNINGS``): the surface's validation compares the two
backends under one controller, the fabric's."""


def tuning_backend(params: Mapping[str, Any]) -> str | None:
    """The backend whose tuning overlay trial params run with (None: the sheet's alone)."""
    if params.get(BACKEND_TUNING, True) is False:
        return None
    return str(params.get("backend", DEFAULT_BACKEND))


def trial_reach_config(trial: Trial, **overrides: Any) -> ReachConfig:
    """The reach config of a trial: its sheet's control tuning (``runtime.tuning``), its
    backend's over it (unless the params say ``backend_tuning: False``), then
    ``overrides`` (for instance ``mode``)."""
    from mantagrid.runtime.tuning import tuned_reach_config

    params = trial.params
    return tuned_reach_config(sheet_of(params), backend=tuning_backend(params), **overrides)


def tuning_digest(params: Mapping[str, Any]) -> str:
    """A hash of the control tuning trial params run with ('' for the code's defaults), so
    that rows made with another tuning run again."""
    from mantagrid.runtime.tuning import sheet_tuning

    tuning = sheet_tuning(sheet_of(params), tuning_backend(params))
    return config_digest(tuning) if tuning else ""


def trial_backend(trial: Trial) -> str:
    return str(trial.params.get("backend", DEFAULT_BACKEND))


def trial_backend_options(trial: Trial) -> dict[str, Any]:
    """What the trial's backend is built with: the sheet's name (``fabric``) or a whole
    fabric config (``fabric_config``, a mapping), for the fabric."""
    if trial.params.get("fabric_config") is not None:
        return {"config": trial.params["fabric_config"]}
    if trial.params.get("surface_config") is not None:
        return {"config": trial.params["surface_config"]}
    fabric = trial.params.get("fabric")
    return {} if fabric is None else {"fabric": fabric}


def trial_platform(trial: Trial, layout: Layout) -> Platform:
    """The platform a trial runs on."""
    from mantagrid.platform.registry import create_platform

    return create_platform(trial_backend(trial), layout, trial_backend_options(trial))

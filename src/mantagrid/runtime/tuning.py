"""Control tunings: what each sheet needs of the reach executor.

The controllers are pure and know nothing of the sheet; how hard to tilt does. The taut
sheet's values are the code's defaults (``control.passing.TIMED_SCHEDULES``,
``control.position.DEFAULT_GAINS``, :class:`~mantagrid.runtime.reach_config.ReachConfig`'s
own defaults). A draped sheet holds each object in a well ~0.2 m deep at its module's
centre, so it needs steeper passing slopes and gentler position gains: those values ship as
package data (``data/control-draped.yaml``, with how each was derived beside it) and are
applied over the defaults by :func:`tuned_reach_config`.

A tuning file is a partial :class:`ReachConfig` (any of its keys, nested ones included);
a user's own file is used the same way (``load_tuning``).
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from mantagrid.configuration import read_yaml, validate
from mantagrid.errors import ConfigError
from mantagrid.runtime.reach_config import ReachConfig

SHEET_TUNINGS: Mapping[str, str | None] = {"taut": None, "draped": "control-draped.yaml"}
"""Sheet kind -> the packaged tuning file (None: the code's defaults)."""

BACKEND_TUNINGS: Mapping[tuple[str, str], str] = {
    ("draped", "surface"): "control-draped-surface.yaml"
}
"""(sheet kind, backend) -> a packaged tuning applied over the sheet's, where that backend's
plant differs from the fabric the sheet's tuning was derived on (the surface's well moves
further per radian of tilt than the fabric's geometry says: docs/control.md)."""


@runtime_checkable
class SheetPlatform(Protocol):
    """A platform that says which sheet it simulates (the fabric backend does, and the
    surface backend: the sheet its parameters were fitted to)."""

    @property
    def sheet(self) -> str: ...


@runtime_checkable
class TunedBackend(Protocol):
    """A platform whose backend has a tuning of its own over its sheet's
    (:data:`BACKEND_TUNINGS`): the surface backend."""

    @property
    def tuning_backend(self) -> str: ...


def platform_sheet(platform: object) -> str | None:
    """The sheet kind of a platform, None where it has none (mock, hardware)."""
    return platform.sheet if isinstance(platform, SheetPlatform) else None


def platform_backend(platform: object) -> str | None:
    """The backend name a platform's tuning overlay is looked up by (None: no overlay)."""
    return platform.tuning_backend if isinstance(platform, TunedBackend) else None


def platform_reach_config(platform: object, **overrides: Any) -> ReachConfig:
    """The reach config for a platform: its sheet's tuning, its backend's over that, then
    ``overrides``."""
    return tuned_reach_config(
        platform_sheet(platform), backend=platform_backend(platform), **overrides
    )


def _tuning_data(data: Any, source: str) -> dict[str, Any]:
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: expected a mapping of reach-config keys")
    if "tuning" in data:  # a derived file: the tuning and how it was made
        data = data["tuning"] or {}
    validate(ReachConfig, data, source)  # every key checked now, not at first use
    return dict(data)


def load_tuning(path: str | Path) -> dict[str, Any]:
    """A tuning (partial reach config) from a YAML file; errors name the file and key."""
    return _tuning_data(read_yaml(path, "control tuning"), str(path))


def sheet_tuning(sheet: str | None, backend: str | None = None) -> dict[str, Any]:
    """The packaged tuning of a sheet kind (``taut``, ``draped``; None: the code's defaults),
    with ``backend``'s overlay over it where :data:`BACKEND_TUNINGS` has one."""
    if sheet is None:
        return {}
    if sheet not in SHEET_TUNINGS:
        raise ConfigError(f"no control tuning for sheet {sheet!r}; known: {sorted(SHEET_TUNINGS)}")
    name = SHEET_TUNINGS[sheet]
    data = {} if name is None else _packaged_tuning(name)
    overlay = BACKEND_TUNINGS.get((sheet, backend)) if backend is not None else None
    if overlay is not None:
        data = merged(data, _packaged_tuning(overlay))
    return data


def _packaged_tuning(name: str) -> dict[str, Any]:
    import yaml

    text = resources.files("mantagrid").joinpath(f"data/{name}").read_text(encoding="utf-8")
    return _tuning_data(yaml.safe_load(text), f"mantagrid/data/{name}")


def merged(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``update`` over it, nested mappings merged key by key."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


def tuned_reach_config(
    sheet: str | None = None,
    tuning: Mapping[str, Any] | None = None,
    *,
    backend: str | None = None,
    **overrides: Any,
) -> ReachConfig:
    """A reach config: the sheet's tuning with ``backend``'s overlay (or ``tuning``), then
    ``overrides`` over it."""
    data = dict(tuning) if tuning is not None else sheet_tuning(sheet, backend)
    return validate(ReachConfig, merged(data, overrides), "reach config")

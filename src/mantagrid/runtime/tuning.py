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


@runtime_checkable
class SheetPlatform(Protocol):
    """A platform that says which sheet it simulates (the fabric backend does, and the
    surface backend: the sheet its parameters were fitted to)."""

    @property
    def sheet(self) -> str: ...


def platform_sheet(platform: object) -> str | None:
    """The sheet kind of a platform, None where it has none (mock, hardware)."""
    return platform.sheet if isinstance(platform, SheetPlatform) else None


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


def sheet_tuning(sheet: str | None) -> dict[str, Any]:
    """The packaged tuning of a sheet kind (``taut``, ``draped``; None: the code's defaults)."""
    if sheet is None:
        return {}
    if sheet not in SHEET_TUNINGS:
        raise ConfigError(f"no control tuning for sheet {sheet!r}; known: {sorted(SHEET_TUNINGS)}")
    name = SHEET_TUNINGS[sheet]
    if name is None:
        return {}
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
    sheet: str | None = None, tuning: Mapping[str, Any] | None = None, **overrides: Any
) -> ReachConfig:
    """A reach config: the sheet's tuning (or ``tuning``), then ``overrides`` over it."""
    data = dict(tuning) if tuning is not None else sheet_tuning(sheet)
    return validate(ReachConfig, merged(data, overrides), "reach config")

"""Backends by name: ``fabric`` (the MuJoCo fabric; ``sim``, its old name, still works),
``surface`` (the reduced-order surface with MuJoCo objects), ``mock`` (rigid surface, no
MuJoCo), ``hardware`` (actuator boards and motion capture, configured by a platform YAML),
and any backend another package provides. The CLI's ``--backend`` looks names up here.

A factory takes the layout and a mapping of backend options (for instance the hardware
backend's ``config`` path) and returns an open :class:`Platform`. Factories import their
backend when called, so importing this module needs no optional extra.

Other packages add backends without touching mantagrid: an entry point in the group
``mantagrid.backends`` whose name is the backend's name and whose object is a factory::

    [project.entry-points."mantagrid.backends"]
    mylab = "mylab.platform:make_platform"

Entry points are looked up (and imported) only when a name is not built in.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from importlib import metadata
from typing import TYPE_CHECKING, Any

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.platform.base import Platform

if TYPE_CHECKING:
    from mantagrid.platform.surface.config import SurfaceConfig

BackendFactory = Callable[[Layout, Mapping[str, Any]], Platform]

ENTRY_POINT_GROUP = "mantagrid.backends"
ALIASES: dict[str, str] = {"sim": "fabric"}
"""Old names that keep working."""

_BACKENDS: dict[str, BackendFactory] = {}


def register_backend(name: str, factory: BackendFactory) -> None:
    """Make ``factory`` available as ``--backend NAME``; re-registering a name replaces it."""
    _BACKENDS[name] = factory


def _entry_points() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def canonical_name(name: str) -> str:
    """The backend's name, with an old alias (``sim``) replaced by the current one."""
    return ALIASES.get(name, name)


def backend_names() -> tuple[str, ...]:
    """Every backend name: built in, registered, provided by an installed package."""
    return tuple(sorted({*_BACKENDS, *ALIASES, *_entry_points()}))


def _factory(name: str) -> BackendFactory:
    key = canonical_name(name)
    if key in _BACKENDS:
        return _BACKENDS[key]
    entry = _entry_points().get(key)
    if entry is None:
        raise ConfigError(f"unknown backend {name!r}; available: {', '.join(backend_names())}")
    try:
        factory = entry.load()
    except Exception as err:  # a broken plug-in must not hide behind a traceback
        raise ConfigError(
            f"backend {name!r} from {entry.value} cannot be loaded: {type(err).__name__}: {err}"
        ) from None
    if not callable(factory):
        raise ConfigError(f"backend {name!r} from {entry.value} is not a factory")
    _BACKENDS[key] = factory
    return factory  # type: ignore[no-any-return]


def create_platform(
    name: str, layout: Layout, options: Mapping[str, Any] | None = None
) -> Platform:
    """Build the backend called ``name`` for ``layout``.

    Every backend takes the option ``dead_actuators`` (``"A4,A11"`` or a list of ids): those
    actuators are dead from the start, stuck at rest (:meth:`Platform.mark_dead`)."""
    options = dict(options or {})
    dead = options.pop("dead_actuators", None)
    ids: tuple[int, ...] = ()
    if dead is not None:
        from mantagrid.dead_actuators import parse_actuators

        text = dead if isinstance(dead, str) else ",".join(str(a) for a in dead)
        ids = parse_actuators(text, layout)  # bad input fails before a backend is built
    platform = _factory(name)(layout, options)
    if ids:
        platform.mark_dead(ids)
    return platform


def _only(name: str, options: Mapping[str, Any], allowed: tuple[str, ...] = ()) -> None:
    unknown = sorted(k for k, v in options.items() if k not in allowed and v is not None)
    if unknown:
        takes = f"only {', '.join(allowed)}" if allowed else "no option"
        raise ConfigError(f"the {name} backend takes {takes}, not {', '.join(unknown)}")


def _fabric(layout: Layout, options: Mapping[str, Any]) -> Platform:
    """``fabric``: ``draped`` (default) or ``taut``; ``config``: a YAML file of
    :class:`~mantagrid.platform.fabric.FabricPlatformConfig`, or the same keys as a mapping
    (what a trial that varies the sheet passes). Not both."""
    _only("fabric", options, ("fabric", "config"))
    from mantagrid.configuration import validate
    from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig, load_config

    sheet, config = options.get("fabric"), options.get("config")
    if sheet is not None and config is not None:
        raise ConfigError("give the fabric backend --fabric or --config, not both")
    if isinstance(config, Mapping):
        return FabricPlatform(layout, validate(FabricPlatformConfig, config, "fabric config"))
    if config is not None:
        return FabricPlatform(layout, load_config(config))
    return FabricPlatform(layout, FabricPlatformConfig.for_sheet(sheet))


def _surface(layout: Layout, options: Mapping[str, Any]) -> Platform:
    """``config``: a surface parameter file (or its contents, a mapping); ``fabric``: the
    sheet whose shipped parameters to use (``draped``, the default, as the fabric's, or
    ``taut``). Not both. ``actuator_max_speed_m_s``: the actuators' speed limit (m/s; None:
    the lag alone; default the firmware's, ``SurfaceConfig``'s)."""
    _only("surface", options, ("config", "fabric", "actuator_max_speed_m_s"))
    from mantagrid.platform.surface import SurfacePlatform
    from mantagrid.surface.params import sheet_params

    path, sheet = options.get("config"), options.get("fabric")
    if path is not None and sheet is not None:
        raise ConfigError("give the surface backend --fabric or --config, not both")
    stepping: dict[str, Any] = {}
    if "actuator_max_speed_m_s" in options:
        stepping["actuator_max_speed_m_s"] = options["actuator_max_speed_m_s"]
    if isinstance(path, Mapping):  # the parameters themselves (what a trial passes)
        from mantagrid.configuration import validate
        from mantagrid.surface.params import SurfaceParams

        given = validate(SurfaceParams, path, "surface params")
        return SurfacePlatform(layout, _surface_config(stepping), given)
    if path is not None:
        return SurfacePlatform(layout, _surface_config({**stepping, "params_file": path}))
    params = None if sheet is None else sheet_params(sheet)
    return SurfacePlatform(layout, _surface_config(stepping), params)


def _surface_config(data: Mapping[str, Any]) -> SurfaceConfig:
    from mantagrid.configuration import validate
    from mantagrid.platform.surface import SurfaceConfig

    return validate(SurfaceConfig, dict(data), "surface backend options")


def _mock(layout: Layout, options: Mapping[str, Any]) -> Platform:
    _only("mock", options)
    from mantagrid.platform.mock import MockPlatform

    return MockPlatform(layout)


def _hardware(layout: Layout, options: Mapping[str, Any]) -> Platform:
    _only("hardware", options, ("config",))
    path = options.get("config")
    if path is None:
        raise ConfigError(
            "the hardware backend needs --config FILE: the platform YAML with the boards, "
            "the mocap and the platform settings (see examples/hardware/platform-2x2.yaml)"
        )
    from mantagrid.platform.hardware.config import load_platform_config
    from mantagrid.platform.hardware.platform import HardwarePlatform

    return HardwarePlatform(layout, load_platform_config(path))


register_backend("fabric", _fabric)
register_backend("surface", _surface)
register_backend("mock", _mock)
register_backend("hardware", _hardware)

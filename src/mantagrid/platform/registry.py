"""Backends by name: ``fabric`` (MuJoCo fabric; ``sim`` is the same), ``surface`` (the
reduced-order surface with MuJoCo objects), ``mock`` (rigid surface, no MuJoCo),
``hardware`` (actuator boards and motion capture, configured by a platform YAML), and any
backend a package registers. The CLI's ``--backend`` option looks names up here.

A factory takes the layout and a mapping of backend options (for instance the hardware
backend's ``config`` path) and returns an open :class:`Platform`. Factories import their
backend when called, so importing this module needs no optional extra.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.platform.base import Platform

BackendFactory = Callable[[Layout, Mapping[str, Any]], Platform]

_BACKENDS: dict[str, BackendFactory] = {}


def register_backend(name: str, factory: BackendFactory) -> None:
    """Make ``factory`` available as ``--backend NAME``; re-registering a name replaces it."""
    _BACKENDS[name] = factory


def backend_names() -> tuple[str, ...]:
    return tuple(sorted(_BACKENDS))


def create_platform(
    name: str, layout: Layout, options: Mapping[str, Any] | None = None
) -> Platform:
    """Build the backend called ``name`` for ``layout``."""
    try:
        factory = _BACKENDS[name]
    except KeyError:
        raise ConfigError(
            f"unknown backend {name!r}; available: {', '.join(backend_names())}"
        ) from None
    return factory(layout, options or {})


def _no_options(name: str, options: Mapping[str, Any]) -> None:
    unknown = sorted(key for key, value in options.items() if value is not None)
    if unknown:
        raise ConfigError(f"the {name} backend takes no option {', '.join(unknown)}")


def _sim(layout: Layout, options: Mapping[str, Any]) -> Platform:
    _no_options("sim", options)
    from mantagrid.platform.sim import SimPlatform

    return SimPlatform(layout)


def _surface(layout: Layout, options: Mapping[str, Any]) -> Platform:
    unknown = sorted(k for k, v in options.items() if k != "config" and v is not None)
    if unknown:
        raise ConfigError(f"the surface backend takes no option {', '.join(unknown)}")
    from mantagrid.platform.surface import SurfaceConfig, SurfacePlatform

    path = options.get("config")
    return SurfacePlatform(layout, SurfaceConfig(params_file=path) if path else None)


def _mock(layout: Layout, options: Mapping[str, Any]) -> Platform:
    _no_options("mock", options)
    from mantagrid.platform.mock import MockPlatform

    return MockPlatform(layout)


def _hardware(layout: Layout, options: Mapping[str, Any]) -> Platform:
    unknown = sorted(k for k, v in options.items() if k != "config" and v is not None)
    if unknown:
        raise ConfigError(f"the hardware backend takes no option {', '.join(unknown)}")
    path = options.get("config")
    if path is None:
        raise ConfigError(
            "the hardware backend needs --config FILE: the platform YAML with the boards, "
            "the mocap and the platform settings (see examples/hardware/platform-2x2.yaml)"
        )
    from mantagrid.platform.hardware.config import load_platform_config
    from mantagrid.platform.hardware.platform import HardwarePlatform

    return HardwarePlatform(layout, load_platform_config(path))


register_backend("sim", _sim)
register_backend("fabric", _sim)
register_backend("surface", _surface)
register_backend("mock", _mock)
register_backend("hardware", _hardware)

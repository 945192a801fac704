"""The platform an environment drives: passed in, or built from a backend name.

With the tracker left at its defaults the backend comes from the registry
(:func:`~mantagrid.platform.registry.create_platform`, any registered backend and its
options); a tracker with noise or dropouts is set in the simulated backends' own configs
(``surface``, ``fabric``, ``mock``), the way each of them takes it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.platform.base import Platform
from mantagrid.platform.registry import canonical_name, create_platform
from mantagrid.platform.tracking import TrackerConfig

SIMULATED = ("surface", "fabric", "mock")
LEARNING_SURFACE_SHEET = "taut"
"""The sheet whose surface parameters the environments' ``surface`` backend runs unless
``backend_options`` name one (``{"fabric": "draped"}``) or a file (``{"config": ...}``):
the taut sheet's, on which the learning example, its trained policies and the PID
baselines of ``docs/rl-learning.md`` were made (the surface backend's own default is the
draped sheet's since 0.6; the environments' PID baselines are not tuned for its well)."""
LEARNING_ACTUATOR_SPEED_M_S: float | None = None
"""The speed limit of that surface's actuators in the environments: none, the lag alone, as
when the trained policies and baselines were made (the surface backend's own default is
the firmware's 0.15 m/s since 0.7). ``backend_options`` (``actuator_max_speed_m_s``) or a
platform passed in choose otherwise."""


def build_platform(
    backend: str,
    layout: Layout,
    tracker: TrackerConfig | None = None,
    options: Mapping[str, Any] | None = None,
) -> Platform:
    """The backend ``backend`` on ``layout``, its simulated tracker set to ``tracker``."""
    options = dict(options or {})
    name = canonical_name(backend)
    if tracker is None or tracker == TrackerConfig():
        if name == "surface":
            if not options.keys() & {"config", "fabric"}:
                options["fabric"] = LEARNING_SURFACE_SHEET
            options.setdefault("actuator_max_speed_m_s", LEARNING_ACTUATOR_SPEED_M_S)
        return create_platform(backend, layout, options)
    if name not in SIMULATED:
        raise ConfigError(
            f"tracker noise and dropouts are options of the simulated backends "
            f"({', '.join(SIMULATED)}), not of {backend!r}"
        )
    if options:
        raise ConfigError(
            f"with tracker noise or dropouts the {name} backend is built here and takes no "
            f"backend options (got {', '.join(sorted(options))}); pass a platform instead"
        )
    if name == "surface":
        return _learning_surface(layout, tracker)
    if name == "fabric":
        from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig

        config = FabricPlatformConfig.for_sheet(None).model_copy(update={"tracker": tracker})
        return FabricPlatform(layout, config)
    from mantagrid.platform.mock import MockConfig, MockPlatform

    return MockPlatform(layout, MockConfig(tracker=tracker))


def _learning_surface(layout: Layout, tracker: TrackerConfig) -> Platform:
    """The environments' surface: the taut sheet's, its actuators as fast as the lag."""
    from mantagrid.platform.surface import SurfaceConfig, SurfacePlatform
    from mantagrid.surface.params import sheet_params

    config = SurfaceConfig(tracker=tracker, actuator_max_speed_m_s=LEARNING_ACTUATOR_SPEED_M_S)
    return SurfacePlatform(layout, config, sheet_params(LEARNING_SURFACE_SHEET))

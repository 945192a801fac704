"""The MuJoCo fabric backend (needs the ``sim`` extra: ``pip install 'mantagrid[sim]'``).

``config.py`` (its settings), ``builder.py`` (layout + settings + objects -> ``MjModel``,
apart from stepping), ``platform.py`` (:class:`FabricPlatform`, stepping it behind the
Platform contract). Imports MuJoCo, ``platform.base``, ``platform.mujoco_base``,
``platform.tracking`` and the pure layers.
"""

from mantagrid.errors import require_extra

require_extra("mujoco", "sim")

from mantagrid.platform.fabric.builder import (  # noqa: E402
    BuiltModel,
    FabricGrid,
    build_model,
    build_spec,
    fabric_grid,
)
from mantagrid.platform.fabric.config import ActuatorConfig, FabricConfig, FabricPlatformConfig  # noqa: E402
from mantagrid.platform.fabric.platform import FabricPlatform  # noqa: E402

__all__ = [
    "ActuatorConfig",
    "BuiltModel",
    "FabricConfig",
    "FabricGrid",
    "FabricPlatform",
    "FabricPlatformConfig",
    "build_model",
    "build_spec",
    "fabric_grid",
]

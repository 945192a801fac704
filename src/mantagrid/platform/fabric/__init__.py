"""The MuJoCo fabric backend (needs the ``sim`` extra: ``pip install 'mantagrid[sim]'``).

``config.py`` (its settings), ``builder.py`` (layout + settings + objects -> ``MjModel``,
apart from stepping), ``platform.py`` (:class:`FabricPlatform`, stepping it behind the
Platform contract). Imports MuJoCo, ``platform.base``, ``platform.mujoco_base``,
``platform.tracking`` and the pure layers.
"""

from mantagrid.errors import require_extra

require_extra("mujoco", "sim")

from mantagrid.platform.fabric.builder import BuiltModel, build_model, build_spec  # noqa: E402
from mantagrid.platform.fabric.config import (  # noqa: E402
    SHEETS,
    ActuatorConfig,
    DrapedSheet,
    FabricPlatformConfig,
    TautSheet,
    load_config,
)
from mantagrid.platform.fabric.platform import FabricPlatform  # noqa: E402
from mantagrid.platform.fabric.sheet import SheetMesh, sheet_summary  # noqa: E402

__all__ = [
    "SHEETS",
    "ActuatorConfig",
    "BuiltModel",
    "DrapedSheet",
    "FabricPlatform",
    "FabricPlatformConfig",
    "SheetMesh",
    "TautSheet",
    "build_model",
    "build_spec",
    "load_config",
    "sheet_summary",
]

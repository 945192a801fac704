"""The MuJoCo fabric backend (needs the ``sim`` extra: ``pip install 'mantagrid[sim]'``)."""

from mantagrid.errors import require_extra

require_extra("mujoco", "sim")

from mantagrid.platform.sim.builder import (  # noqa: E402
    BuiltModel,
    FabricGrid,
    build_model,
    build_spec,
    fabric_grid,
)
from mantagrid.platform.sim.config import ActuatorConfig, FabricConfig, SimConfig  # noqa: E402
from mantagrid.platform.sim.platform import SimPlatform  # noqa: E402

__all__ = [
    "ActuatorConfig",
    "BuiltModel",
    "FabricConfig",
    "FabricGrid",
    "SimConfig",
    "SimPlatform",
    "build_model",
    "build_spec",
    "fabric_grid",
]

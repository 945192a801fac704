"""The reduced-order fabric surface (pure: numpy only, no MuJoCo).

:class:`SurfaceShape` computes the height of the draped sheet at any point from the actuator
heights; :class:`SurfaceParams` holds the model's parameters (fitted to the fabric simulation
by ``mantagrid surface calibrate``). The MuJoCo backend that puts objects on this surface is
:mod:`mantagrid.platform.surface`; its calibration :mod:`mantagrid.calibration.surface`.

Imports numpy, pyyaml, pydantic, ``layout``, ``errors`` and ``configuration`` only.
"""

from mantagrid.surface.params import (
    DEFAULT_PARAMS_PATH,
    SurfaceParams,
    default_params,
    load_params,
    save_params,
)
from mantagrid.surface.shape import SurfaceShape

__all__ = [
    "DEFAULT_PARAMS_PATH",
    "SurfaceParams",
    "SurfaceShape",
    "default_params",
    "load_params",
    "save_params",
]

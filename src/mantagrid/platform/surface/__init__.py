"""The reduced-order surface backend (needs the ``sim`` extra for MuJoCo's contacts).

``config.py`` (its settings), ``builder.py`` (the MuJoCo model of the objects and their
contact tiles), ``platform.py`` (:class:`SurfacePlatform`: the pure
:mod:`mantagrid.surface` shape under MuJoCo objects, behind the Platform contract).
Imports MuJoCo, ``platform.base``, ``platform.mujoco_base``, ``platform.tracking`` and the
pure layers; its calibration against the fabric is :mod:`mantagrid.calibration.surface`.
"""

from mantagrid.errors import require_extra

require_extra("mujoco", "sim")

from mantagrid.platform.surface.builder import SurfaceModel, build_surface_model  # noqa: E402
from mantagrid.platform.surface.config import SurfaceConfig  # noqa: E402
from mantagrid.platform.surface.platform import SurfacePlatform  # noqa: E402

__all__ = ["SurfaceConfig", "SurfaceModel", "SurfacePlatform", "build_surface_model"]

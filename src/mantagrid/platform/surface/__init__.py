"""The reduced-order surface backend (needs the ``sim`` extra for MuJoCo's contacts)."""

from mantagrid.errors import require_extra

require_extra("mujoco", "sim")

from mantagrid.platform.surface.builder import SurfaceModel, build_surface_model  # noqa: E402
from mantagrid.platform.surface.config import SurfaceConfig  # noqa: E402
from mantagrid.platform.surface.platform import SurfacePlatform  # noqa: E402

__all__ = ["SurfaceConfig", "SurfaceModel", "SurfacePlatform", "build_surface_model"]

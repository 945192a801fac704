"""Cloth on a grid of attachment points (pure: numpy only, no MuJoCo).

- :mod:`.mesh`: :class:`~.mesh.ClothMesh`, the cloth's material grid (true size, flat):
  vertices, triangles, edges, lumped area weights, the vertex at each actuator;
- :mod:`.drape`: :func:`~.drape.compute_drape`, the shape a slack cloth takes hanging from
  its attachment points (an inextensible, compression-free net under gravity), and
  :class:`~.drape.DrapeShape`, that shape resampled to any resolution, saved and loaded;
- :mod:`.cache`: drapes computed once per geometry and kept (shipped ones for the common
  grids, a user cache for the rest).

The fabric backend builds its MuJoCo sheet on these shapes; imports numpy, ``layout`` and
``errors`` only.
"""

from mantagrid.cloth.cache import drape_for
from mantagrid.cloth.drape import DrapeSettings, DrapeShape, compute_drape
from mantagrid.cloth.mesh import ClothMesh

__all__ = ["ClothMesh", "DrapeSettings", "DrapeShape", "compute_drape", "drape_for"]

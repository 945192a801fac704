"""The cloth's material grid: where every vertex is on the flat, true-size sheet."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from mantagrid.layout import Layout

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class ClothMesh:
    """A rows x cols platform's cloth, ``cells_per_module`` cells along a module side.

    Vertices are numbered row-major along +x, rows along +y (``iy = 0`` at the bottom edge,
    -y); ``slack_ratio`` is cloth length per actuator pitch (0.6 m of cloth per 0.5 m module
    is 1.2). Two triangles per cell, the diagonal alternating so that the mesh has no
    preferred shear direction.
    """

    rows: int
    cols: int
    cells_per_module: int
    pitch_m: float = 0.5
    slack_ratio: float = 1.2

    @classmethod
    def for_layout(cls, layout: Layout, cells_per_module: int, slack_ratio: float) -> ClothMesh:
        return cls(layout.rows, layout.cols, cells_per_module, layout.pitch_m, slack_ratio)

    @property
    def nx(self) -> int:
        return self.cols * self.cells_per_module + 1

    @property
    def ny(self) -> int:
        return self.rows * self.cells_per_module + 1

    @property
    def n_vertices(self) -> int:
        return self.nx * self.ny

    @property
    def cloth_size_m(self) -> tuple[float, float]:
        """Side lengths of the cloth (x, y), flat."""
        side = self.slack_ratio * self.pitch_m
        return (self.cols * side, self.rows * side)

    def index(self, ix: int, iy: int) -> int:
        return iy * self.nx + ix

    def actuator_vertex(self, actuator: int) -> int:
        """The vertex held by actuator ``actuator`` (row-major from the top-left)."""
        r, c = divmod(actuator, self.cols + 1)
        n = self.cells_per_module
        return self.index(c * n, (self.rows - r) * n)

    @cached_property
    def actuator_vertices(self) -> IntArray:
        n_act = (self.rows + 1) * (self.cols + 1)
        return np.array([self.actuator_vertex(a) for a in range(n_act)], dtype=np.int64)

    def uv(self) -> FloatArray:
        """(n_vertices, 2) material coordinates in modules (0..cols, 0..rows)."""
        u = np.arange(self.nx) / self.cells_per_module
        v = np.arange(self.ny) / self.cells_per_module
        uu, vv = np.meshgrid(u, v)
        return np.stack([uu.ravel(), vv.ravel()], axis=1)

    def flat_positions(self) -> FloatArray:
        """(n_vertices, 3): the cloth laid flat at its true size, centred, z = 0."""
        side = self.slack_ratio * self.pitch_m
        uv = self.uv()
        out = np.zeros((self.n_vertices, 3))
        out[:, 0] = (uv[:, 0] - self.cols / 2) * side
        out[:, 1] = (uv[:, 1] - self.rows / 2) * side
        return out

    @cached_property
    def triangles(self) -> IntArray:
        tris: list[tuple[int, int, int]] = []
        for iy in range(self.ny - 1):
            for ix in range(self.nx - 1):
                a = self.index(ix, iy)
                b, c, d = a + 1, a + self.nx, a + self.nx + 1
                if (ix + iy) % 2 == 0:
                    tris += [(a, b, d), (a, d, c)]
                else:
                    tris += [(a, b, c), (b, d, c)]
        return np.array(tris, dtype=np.int64)

    def edge_classes(self) -> list[IntArray]:
        """Every mesh edge (grid lines and each cell's diagonal), in 8 classes in which no
        two edges share a vertex (so a class can be projected in one vectorised step)."""
        nx, ny = self.nx, self.ny
        classes: list[list[tuple[int, int]]] = []
        for par in (0, 1):
            classes.append(
                [
                    (self.index(ix, iy), self.index(ix + 1, iy))
                    for iy in range(ny)
                    for ix in range(par, nx - 1, 2)
                ]
            )
            classes.append(
                [
                    (self.index(ix, iy), self.index(ix, iy + 1))
                    for iy in range(par, ny - 1, 2)
                    for ix in range(nx)
                ]
            )
        for px in (0, 1):
            for py in (0, 1):
                diagonals = []
                for iy in range(py, ny - 1, 2):
                    for ix in range(px, nx - 1, 2):
                        if (ix + iy) % 2 == 0:
                            diagonals.append((self.index(ix, iy), self.index(ix + 1, iy + 1)))
                        else:
                            diagonals.append((self.index(ix + 1, iy), self.index(ix, iy + 1)))
                classes.append(diagonals)
        return [np.array(c, dtype=np.int64) for c in classes if c]

    def lumped_area_weights(self) -> FloatArray:
        """Each vertex's share of the cloth's area (sums to 1): interior 1, edge 1/2,
        corner 1/4, normalised."""
        wx = np.ones(self.nx)
        wx[[0, -1]] = 0.5
        wy = np.ones(self.ny)
        wy[[0, -1]] = 0.5
        weights = np.outer(wy, wx).ravel()
        return np.asarray(weights / weights.sum(), dtype=np.float64)

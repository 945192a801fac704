"""The sheet's mesh: where its vertices start, its triangles, and the height under a point.

Two sheets (``FabricPlatformConfig.fabric``):

- **draped** (the paper's): the cloth's material grid (:class:`~mantagrid.cloth.ClothMesh`)
  placed on the drape of an inextensible cloth hanging from the actuator tops
  (:func:`~mantagrid.cloth.drape_for`), so the flex starts at rest in its draped shape;
  each vertex carries its share of the cloth's area;
- **taut** (the first one): a flat grid over the actuator span plus a margin, every vertex
  the same mass; it sags by stretching.

:class:`SheetMesh` answers what the platform asks of the sheet: the vertex at each actuator,
the sheet's footprint, and the height of its surface under a point (barycentric in the
triangle that covers the point — the top one where a fold covers it twice — on the draped
sheet; bilinear over the rest-grid cell on the taut one, as it always was).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mantagrid.cloth import ClothMesh, DrapeSettings, drape_for
from mantagrid.cloth.mesh import FloatArray, IntArray
from mantagrid.layout import Layout
from mantagrid.platform.fabric.config import DrapedSheet, TautSheet


@dataclass(frozen=True)
class SheetMesh:
    """A sheet as built: its start positions (platform frame, z from the rest height) and
    how to look things up on it."""

    kind: str
    points: FloatArray
    """(n_vertices, 3) vertex positions at the start, z relative to the rest height."""
    triangles: IntArray
    shape: tuple[int, int]
    """(ny, nx): vertices along y and along x on the material grid."""
    actuator_vertices: IntArray
    masses: FloatArray | None
    """Per-vertex masses (kg), or None for equal shares."""
    cloth_size_m: tuple[float, float]
    cells_per_module: int
    xs: FloatArray | None = None
    ys: FloatArray | None = None
    """The taut sheet's rest grid lines (None on the draped sheet)."""

    @property
    def n_vertices(self) -> int:
        return int(self.points.shape[0])

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the sheet at the start."""
        p = self.points
        return (
            float(p[:, 0].min()),
            float(p[:, 0].max()),
            float(p[:, 1].min()),
            float(p[:, 1].max()),
        )

    def height_at(self, vertices: FloatArray, x: float, y: float) -> float:
        """The sheet's surface height (world z) under (x, y), from the current vertices."""
        if self.xs is not None and self.ys is not None:
            return _bilinear_height(vertices, self.xs, self.ys, x, y)
        return _barycentric_height(vertices, self.triangles, x, y)

    def rest_height_under(self, vertices: FloatArray, x: float, y: float, radius: float) -> float:
        """The highest surface point under a footprint of ``radius`` at (x, y): where an
        object placed there rests (the draped sheet is a pocket, so a flat-bottomed object
        placed by its centre's height alone would start inside the sloped sheet)."""
        centre = self.height_at(vertices, x, y)
        if self.kind == "taut":
            return centre
        heights = [centre]
        for k in range(12):
            a = 2.0 * np.pi * k / 12
            z = self.height_at(vertices, x + radius * np.cos(a), y + radius * np.sin(a))
            if np.isfinite(z):
                heights.append(z)
        return max(heights)


def _bilinear_height(
    vertices: FloatArray, xs: FloatArray, ys: FloatArray, x: float, y: float
) -> float:
    z = vertices[:, 2].reshape(len(ys), len(xs))
    ix = int(np.clip(np.searchsorted(xs, x) - 1, 0, len(xs) - 2))
    iy = int(np.clip(np.searchsorted(ys, y) - 1, 0, len(ys) - 2))
    tx = float(np.clip((x - xs[ix]) / (xs[ix + 1] - xs[ix]), 0.0, 1.0))
    ty = float(np.clip((y - ys[iy]) / (ys[iy + 1] - ys[iy]), 0.0, 1.0))
    return float(
        (1 - tx) * (1 - ty) * z[iy, ix]
        + tx * (1 - ty) * z[iy, ix + 1]
        + (1 - tx) * ty * z[iy + 1, ix]
        + tx * ty * z[iy + 1, ix + 1]
    )


def _barycentric_height(vertices: FloatArray, triangles: IntArray, x: float, y: float) -> float:
    a, b, c = vertices[triangles[:, 0]], vertices[triangles[:, 1]], vertices[triangles[:, 2]]
    v0 = b[:, :2] - a[:, :2]
    v1 = c[:, :2] - a[:, :2]
    v2 = np.array([x, y]) - a[:, :2]
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        l1 = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
        l2 = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
    l0 = 1.0 - l1 - l2
    inside = (l0 >= -1e-9) & (l1 >= -1e-9) & (l2 >= -1e-9) & (np.abs(den) > 1e-14)
    if not np.any(inside):
        return float("nan")
    z = l0[inside] * a[inside, 2] + l1[inside] * b[inside, 2] + l2[inside] * c[inside, 2]
    return float(z.max())


def taut_sheet(layout: Layout, sheet: TautSheet) -> SheetMesh:
    """The flat sheet over the actuator span plus ``margin_m``, one vertex on every actuator."""
    n = sheet.cells_per_module

    def axis(n_modules: int) -> FloatArray:
        half = n_modules * layout.pitch_m / 2
        inner = np.linspace(-half, half, n_modules * n + 1)
        if sheet.margin_m <= 0.0:
            return inner
        return np.concatenate([[-half - sheet.margin_m], inner, [half + sheet.margin_m]])

    xs, ys = axis(layout.cols), axis(layout.rows)
    nx, ny = len(xs), len(ys)
    points = np.array([(x, y, 0.0) for y in ys for x in xs])
    triangles = _alternating_triangles(nx, ny)
    actuators = []
    for a in range(layout.n_actuators):
        ax, ay = layout.actuator_xy(a)
        ix, iy = int(np.argmin(np.abs(xs - ax))), int(np.argmin(np.abs(ys - ay)))
        actuators.append(iy * nx + ix)
    size = (float(xs[-1] - xs[0]), float(ys[-1] - ys[0]))
    return SheetMesh(
        "taut", points, triangles, (ny, nx), np.array(actuators), None, size, n, xs, ys
    )


def _alternating_triangles(nx: int, ny: int) -> IntArray:
    """Two triangles per cell, the diagonal alternating (no preferred shear direction)."""
    tris = []
    for iy in range(ny - 1):
        for ix in range(nx - 1):
            a = iy * nx + ix
            b, c, d = a + 1, a + nx, a + nx + 1
            tris += [(a, b, d), (a, d, c)] if (ix + iy) % 2 == 0 else [(a, b, c), (b, d, c)]
    return np.array(tris, dtype=np.int64)


def draped_sheet(
    layout: Layout, sheet: DrapedSheet, progress: Callable[[str], None] | None = None
) -> SheetMesh:
    """The cloth placed on its drape (computed once per geometry and cached)."""
    drape = drape_for(
        layout,
        sheet.slack_ratio,
        DrapeSettings(cells_per_module=sheet.drape_cells_per_module),
        progress=progress,
    )
    mesh = ClothMesh.for_layout(layout, sheet.cells_per_module, sheet.slack_ratio)
    area = mesh.cloth_size_m[0] * mesh.cloth_size_m[1]
    masses = sheet.areal_density_kg_m2 * area * mesh.lumped_area_weights()
    return SheetMesh(
        "draped",
        drape.resample(sheet.cells_per_module),
        mesh.triangles,
        (mesh.ny, mesh.nx),
        mesh.actuator_vertices,
        masses,
        mesh.cloth_size_m,
        sheet.cells_per_module,
    )


def sheet_summary(mesh: SheetMesh) -> dict[str, object]:
    """What a user wants to know of a built sheet (``mantagrid model --json``)."""
    width, height = mesh.cloth_size_m
    return {
        "kind": mesh.kind,
        "cloth_m": [round(width, 6), round(height, 6)],
        "cells_per_module": mesh.cells_per_module,
        "vertices": mesh.n_vertices,
        "triangles": int(mesh.triangles.shape[0]),
    }


def sheet_mesh(
    layout: Layout, sheet: DrapedSheet | TautSheet, progress: Callable[[str], None] | None = None
) -> SheetMesh:
    if isinstance(sheet, TautSheet):
        return taut_sheet(layout, sheet)
    return draped_sheet(layout, sheet, progress)

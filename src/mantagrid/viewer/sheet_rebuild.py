"""The sheet rebuilt from the actuator heights, where no mesh was recorded.

A run folder always holds the measured actuator heights; it holds the fabric's own vertices
only where the sheet recorder ran (``recording/sheet.py``). Where it did not (old folders,
the surface, mock and hardware backends), the replay draws the surface that the surface
backend computes from those heights (:class:`~mantagrid.surface.shape.SurfaceShape`: the
bilinear patch through each module's four actuator tops minus the fitted sag, and the
hanging margin), sampled on a regular grid. Every term of the sag vanishes at the corners,
so the rebuilt sheet passes through every actuator top exactly.

Which parameters: the run's own ``surface_params`` (a surface-backend run records them in
its config), else the shipped fit to the sheet the run's fabric config names (taut or
draped), else the fit to the default (draped) sheet; the mock
backend's sheet is the plain bilinear surface (no sag, no margin), as the mock computes it.

Pure: numpy, the layout and the surface model only.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mantagrid.configuration import validate
from mantagrid.layout import Layout
from mantagrid.surface.params import (
    DEFAULT_PARAMS_PATH,
    SHEET_PARAMS_PATHS,
    SurfaceParams,
    default_params,
    sheet_params,
)
from mantagrid.surface.shape import SurfaceShape
from mantagrid.viewer.live_frames import grid_faces

FloatArray = NDArray[np.float64]

POINTS_PER_MODULE = 8
"""Grid cells per module side of the rebuilt sheet."""

BILINEAR = SurfaceParams(
    inner_edge_sag_m=0.0,
    outer_edge_sag_m=0.0,
    interior_sag_m=0.0,
    margin_m=0.0,
)
"""The plain bilinear surface through the actuator tops (the mock backend's sheet)."""


def _axis(lines: FloatArray, per_module: int, margin_m: float) -> FloatArray:
    """Sample points along one axis: the actuator lines themselves (exactly), ``per_module``
    cells between two of them, and one line at the margin's edge on each side."""
    lines = np.sort(lines)
    points = [lines[:1]]
    for lo, hi in itertools.pairwise(lines):
        step = np.linspace(lo, hi, per_module + 1)[1:]
        step[-1] = hi
        points.append(step)
    inner = np.concatenate(points)
    if margin_m <= 0.0:
        return inner
    return np.concatenate([[lines[0] - margin_m], inner, [lines[-1] + margin_m]])


class SheetRebuild:
    """Vertices of the sheet for given actuator heights, at fixed points: a regular grid
    (the actuator lines exactly, ``per_module`` cells between two, the margin's edge), or
    given points with their triangles (:meth:`on_points`: a recorded mesh's, for the frames
    past its last sample)."""

    def __init__(
        self,
        layout: Layout,
        rest_height_m: float,
        params: SurfaceParams,
        *,
        per_module: int = POINTS_PER_MODULE,
    ) -> None:
        self.layout = layout
        self.rest_height_m = float(rest_height_m)
        self.params = params
        self.shape = SurfaceShape(layout, params)
        tops = np.asarray(layout.actuator_positions, dtype=float)
        xs = _axis(np.unique(tops[:, 0]), per_module, params.margin_m)
        ys = _axis(np.unique(tops[:, 1]), per_module, params.margin_m)
        gx, gy = np.meshgrid(xs, ys)
        self._x = gx.reshape(-1)
        self._y = gy.reshape(-1)
        self.faces = grid_faces(ys.size, xs.size)

    @classmethod
    def on_points(
        cls,
        layout: Layout,
        rest_height_m: float,
        params: SurfaceParams,
        xy: ArrayLike,
        faces: ArrayLike,
    ) -> SheetRebuild:
        """The rebuilt sheet at the points ``xy`` (V, 2) over ``faces``; a point beyond the
        model's margin continues its droop."""
        rebuild = cls(layout, rest_height_m, params, per_module=1)
        points = np.asarray(xy, dtype=float).reshape(-1, 2)
        rebuild._x = points[:, 0].copy()
        rebuild._y = points[:, 1].copy()
        rebuild.faces = np.asarray(faces, dtype=np.int64)
        return rebuild

    @property
    def n_vertices(self) -> int:
        return int(self._x.size)

    def vertices(self, heights: ArrayLike) -> FloatArray:
        """(V, 3) absolute positions of the sheet for actuator ``heights`` (relative to rest)."""
        z, _ = self.shape.height(self._x, self._y, heights)
        return np.column_stack([self._x, self._y, self.rest_height_m + z])


def rebuild_params(platform: Mapping[str, Any]) -> tuple[SurfaceParams, str]:
    """The surface parameters to rebuild a run's sheet with, from its config's ``platform``
    block, and a few words saying which."""
    backend = str(platform.get("backend", ""))
    if backend == "MockPlatform" or backend == "mock":
        return BILINEAR, "bilinear surface through the actuator tops (the mock's sheet)"
    recorded = platform.get("surface_params")
    if isinstance(recorded, Mapping):
        params = validate(SurfaceParams, dict(recorded), "config.yaml: platform.surface_params")
        return params, "surface model with the run's own parameters"
    sheet = _recorded_sheet(platform)
    if sheet in SHEET_PARAMS_PATHS:
        return sheet_params(sheet), (
            f"surface model fitted to the fabric's {sheet} sheet "
            f"(mantagrid/{SHEET_PARAMS_PATHS[sheet]})"
        )
    return default_params(), (
        f"surface model fitted to the fabric's default sheet (mantagrid/{DEFAULT_PARAMS_PATH})"
    )


def _recorded_sheet(platform: Mapping[str, Any]) -> str | None:
    """The fabric sheet kind a run's ``platform`` block records (``fabric.fabric.kind``)."""
    fabric = platform.get("fabric")
    sheet = fabric.get("fabric") if isinstance(fabric, Mapping) else None
    kind = sheet.get("kind") if isinstance(sheet, Mapping) else None
    return None if kind is None else str(kind)

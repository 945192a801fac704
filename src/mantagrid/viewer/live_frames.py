"""From a running platform to the viewer's plain data (:mod:`mantagrid.viewer.frames`).

The sheet each backend can show:

- the fabric (``fabric_vertices()``): its simulated vertices over its own triangles
  (``SheetFrame.source = "simulated"``);
- the surface backend: its computed surface (``SurfaceShape``) sampled on a regular grid
  (``"computed"``);
- the mock: the bilinear surface through the actuator tops that it moves its objects on
  (``"computed"``); any other backend (hardware): the same bilinear surface through the
  measured actuator tops, ``"reconstructed"``.

No viser and no MuJoCo here (duck typing on the platform), so it is tested without either.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import Observation, Platform
from mantagrid.recording.recorder import StepRecord
from mantagrid.surface.shape import SurfaceShape
from mantagrid.viewer.frames import (
    FloatArray,
    IntArray,
    ObjectPose,
    SceneSetup,
    SheetFrame,
    ViewerFrame,
)

CELLS_PER_MODULE = 8
"""Sample points per module side of a computed or reconstructed sheet."""


def grid_faces(ny: int, nx: int) -> IntArray:
    """Two triangles per cell of a row-major grid of ``ny`` × ``nx`` points."""
    rows, cols = np.meshgrid(np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
    a = (rows * nx + cols).reshape(-1)
    b, c, d = a + 1, a + nx, a + nx + 1
    return np.concatenate([np.column_stack([a, c, b]), np.column_stack([b, c, d])]).astype(np.int64)


def sample_points(layout: Layout, cells: int = CELLS_PER_MODULE) -> tuple[FloatArray, FloatArray]:
    """The x and y coordinates of the sampling grid over the workspace (y from the top)."""
    xs = np.linspace(layout.x_min, layout.x_min + layout.width_m, layout.cols * cells + 1)
    ys = np.linspace(layout.y_max, layout.y_max - layout.height_m, layout.rows * cells + 1)
    return xs, ys


def bilinear_sheet(
    layout: Layout, heights: FloatArray, rest_height_m: float, cells: int = CELLS_PER_MODULE
) -> FloatArray:
    """(V, 3) vertices of the bilinear surface through the actuator tops (``heights``
    relative to rest), on :func:`sample_points`' grid, row-major."""
    grid = np.asarray(heights, dtype=float).reshape(layout.rows + 1, layout.cols + 1)
    t = np.linspace(0.0, 1.0, cells + 1)[:-1]
    rows = np.concatenate([r + t for r in range(layout.rows)] + [np.array([layout.rows])])
    cols = np.concatenate([c + t for c in range(layout.cols)] + [np.array([layout.cols])])
    r0 = np.minimum(rows.astype(int), layout.rows - 1)
    c0 = np.minimum(cols.astype(int), layout.cols - 1)
    fv, fu = (rows - r0)[:, None], (cols - c0)[None, :]
    tl = grid[r0][:, c0]
    tr = grid[r0][:, c0 + 1]
    bl = grid[r0 + 1][:, c0]
    br = grid[r0 + 1][:, c0 + 1]
    z = (1 - fu) * (1 - fv) * tl + fu * (1 - fv) * tr + (1 - fu) * fv * bl + fu * fv * br
    xs, ys = sample_points(layout, cells)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.reshape(-1), gy.reshape(-1), z.reshape(-1) + rest_height_m])


def backend_name(platform: Platform) -> str:
    """The name the page shows: the backend's class name without ``Platform``."""
    name = type(platform).__name__
    return (name.removesuffix("Platform") or name).lower()


class SheetSource:
    """The sheet of one platform, frame after frame (see the module docstring)."""

    def __init__(self, platform: Platform, cells: int = CELLS_PER_MODULE) -> None:
        self.platform = platform
        self.cells = cells
        layout = platform.layout
        self.kind = self._kind(platform)
        if self.kind == "simulated":
            self.faces: IntArray = np.asarray(_fabric_triangles(platform), dtype=np.int64)
        else:
            self.faces = grid_faces(layout.rows * cells + 1, layout.cols * cells + 1)

    @staticmethod
    def _kind(platform: Platform) -> str:
        if callable(getattr(platform, "fabric_vertices", None)):
            return "simulated"
        if isinstance(getattr(platform, "shape", None), SurfaceShape):
            return "computed"
        return "computed" if type(platform).__name__ == "MockPlatform" else "reconstructed"

    def frame(self, measured: FloatArray) -> SheetFrame:
        """The sheet now (``measured``: the actuator heights, for the bilinear sheet)."""
        platform = self.platform
        rest = platform.limits.rest_height_m
        if self.kind == "simulated":
            vertices: FloatArray = np.asarray(
                platform.fabric_vertices(),  # type: ignore[attr-defined]
                dtype=np.float64,
            )
            return SheetFrame(vertices, "simulated")
        shape = getattr(platform, "shape", None)
        if isinstance(shape, SurfaceShape):
            xs, ys = sample_points(platform.layout, self.cells)
            gx, gy = np.meshgrid(xs, ys)
            z, _ = shape.height(gx, gy, measured)
            points = np.column_stack([gx.reshape(-1), gy.reshape(-1), z.reshape(-1) + rest])
            return SheetFrame(points.astype(np.float64), "computed")
        return SheetFrame(bilinear_sheet(platform.layout, measured, rest, self.cells), self.kind)


def _fabric_triangles(platform: Platform) -> Any:
    built = getattr(platform, "built", None)
    sheet = getattr(built, "sheet", None)
    return getattr(sheet, "triangles", np.zeros((0, 3), dtype=np.int64))


def scene_setup(
    platform: Platform,
    objects: Sequence[ObjectSpec],
    sheet: SheetSource | None = None,
    *,
    targets: Mapping[str, tuple[float, float]] | None = None,
    routes: Mapping[str, tuple[int, ...]] | None = None,
) -> SceneSetup:
    """The setup of a run on ``platform`` with ``objects``."""
    return SceneSetup(
        layout=platform.layout,
        rest_height_m=platform.limits.rest_height_m,
        objects=tuple(objects),
        backend=backend_name(platform),
        faces=None if sheet is None else sheet.faces,
        targets=dict(targets or {}),
        routes=dict(routes or {}),
    )


def frame_from_observation(
    observation: Observation,
    sheet: SheetSource | None = None,
    events: Sequence[Event] = (),
) -> ViewerFrame:
    """A frame of ``observation`` (commands in force, measured heights, tracked poses)."""
    measured = np.asarray(observation.actuator_heights, dtype=float)
    return ViewerFrame(
        time_s=float(observation.time_s),
        commanded=np.asarray(observation.applied_commands, dtype=float),
        measured=measured,
        objects={
            name: ObjectPose(
                np.asarray(pose.position, dtype=float),
                np.asarray(pose.quaternion, dtype=float),
                bool(pose.valid),
            )
            for name, pose in observation.objects.items()
        },
        sheet=None if sheet is None else sheet.frame(measured),
        events=(*events, *observation.events),
    )


def frame_from_step(
    step: StepRecord, sheet: SheetSource | None = None, events: Sequence[Event] = ()
) -> ViewerFrame:
    """A frame of one control period of the loop (``events``: the programs' events of the
    period; the platform's are in the observation)."""
    return frame_from_observation(step.observation, sheet, events)

"""What the viewer shows, as plain data: a :class:`SceneSetup` and frames.

The live viewer (a recorder in the episode loop) and the replay of a run folder both turn
what they have into these, and the 3D scene (``viewer/scene.py``, viser) draws only these.
So the scene is tested without a simulation, and a replay and a live run look the same.

Coordinates: the platform frame (``docs/architecture.md``): origin at the platform centre at
floor level, +x right, +y up in the top view, +z up, metres. Heights are absolute here
(the actuator top is ``rest_height_m + height``), unlike the Platform's commands, which are
relative to the rest height.

Pure: numpy, the layout, objects and events only; no viser, no MuJoCo, no file formats.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class ObjectPose:
    """One object in one frame: where it is and whether the tracker saw it."""

    position: FloatArray
    """(x, y, z), metres, platform frame."""
    quaternion: FloatArray
    """(w, x, y, z), unit."""
    valid: bool = True


@dataclass(frozen=True)
class SheetFrame:
    """The sheet's surface in one frame: vertex positions over the setup's triangles."""

    vertices: FloatArray
    """(V, 3) absolute positions, metres."""
    source: str
    """How it was obtained: ``simulated`` (the fabric's own vertices), ``recorded`` (read back
    from a run folder), ``computed`` (the surface backend's sheet) or ``reconstructed``
    (rebuilt from the actuator heights where no mesh was recorded)."""


@dataclass(frozen=True)
class SceneSetup:
    """What does not change during a run: the grid, the objects, the sheet's triangles."""

    layout: Layout
    rest_height_m: float
    objects: tuple[ObjectSpec, ...]
    backend: str
    """The backend's registry name or class name, shown in the page."""
    faces: IntArray | None = None
    """(F, 3) vertex indices of the sheet's triangles; ``None`` when no sheet is drawn."""
    targets: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    """Object name to its target (x, y)."""
    routes: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    """Object name to its planned module path."""

    def actuator_tops(self, heights: FloatArray) -> FloatArray:
        """(N, 3) positions of the actuator tops for heights relative to the rest height."""
        xy = self.layout.actuator_positions
        z = self.rest_height_m + np.asarray(heights, dtype=float).reshape(-1)
        return np.column_stack([xy, z])


@dataclass(frozen=True)
class ViewerFrame:
    """Everything that moves, at one instant (the end of a control period)."""

    time_s: float
    commanded: FloatArray
    """(N,) commands in force, metres relative to the rest height."""
    measured: FloatArray
    """(N,) measured actuator heights, metres relative to the rest height."""
    objects: Mapping[str, ObjectPose]
    sheet: SheetFrame | None = None
    events: tuple[Event, ...] = ()
    """Events that happened during the period that ended with this frame."""

"""The fabric's mesh recorder for a job's run folder (``recording/sheet.py``).

On by default for the jobs of ``demo``, ``reach`` and ``run`` on the fabric backend, at
:func:`~mantagrid.recording.sheet.default_every` (a mesh every 2 control periods, sparser
on large sheets); other backends have no simulated mesh (the replay rebuilds the sheet
from the actuator heights). The platform is asked duck-typed, as the viewer does
(``fabric_vertices()`` and ``built.sheet.triangles``), so this module never imports MuJoCo.
"""

from __future__ import annotations

from typing import Any

from mantagrid.platform.base import Platform
from mantagrid.recording import RunFolder
from mantagrid.recording.sheet import SHEET_DIR, SheetRecorder, default_every

AUTO = -1
"""``sheet_every=AUTO``: the default rate for the platform's sheet."""


def fabric_triangles(platform: Platform) -> Any:
    """The triangles of a fabric platform's sheet, or None for another backend."""
    sheet = getattr(getattr(platform, "built", None), "sheet", None)
    return getattr(sheet, "triangles", None)


def sheet_recorder(
    platform: Platform, folder: RunFolder, every: int = AUTO
) -> SheetRecorder | None:
    """A recorder of the platform's mesh into ``folder``'s ``sheet/``, or None (not a fabric
    platform, or ``every`` 0: off)."""
    vertices = getattr(platform, "fabric_vertices", None)
    faces = fabric_triangles(platform)
    if every == 0 or vertices is None or faces is None:
        return None
    if every == AUTO:
        n_vertices = int(faces.max()) + 1 if len(faces) else 0
        every = default_every(n_vertices, platform.control_period_s)
    return SheetRecorder(folder.path_for(SHEET_DIR), vertices, faces, every=every)

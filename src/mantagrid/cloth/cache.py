"""Drapes computed once and kept: the ones shipped with the package, then a user cache.

A drape depends on the grid, the pitch, the slack ratio and the drape settings (its cache
key holds all of them and a format number). :func:`drape_for` looks in the package's
``data/drapes/`` (the grids the experiments and tests use), then in the user cache
(``$MANTAGRID_CACHE_DIR/drapes``, else ``$XDG_CACHE_HOME/mantagrid/drapes``, else
``~/.cache/mantagrid/drapes``), and computes and stores it there otherwise (a 2x2 sheet at
16 cells per module takes about 10 s; larger grids longer). A cache that cannot be written
is skipped, not an error.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import asdict, replace
from importlib import resources
from pathlib import Path

import numpy as np

from mantagrid.cloth.drape import (
    DEFAULT_DRAPE,
    DRAPE_FORMAT_VERSION,
    DrapeSettings,
    DrapeShape,
    compute_drape,
)
from mantagrid.cloth.mesh import ClothMesh
from mantagrid.layout import Layout


def drape_key(layout: Layout, slack_ratio: float, settings: DrapeSettings) -> str:
    """The file stem a drape is stored under."""
    payload = json.dumps(
        {
            "rows": layout.rows,
            "cols": layout.cols,
            "pitch": round(layout.pitch_m, 9),
            "slack": round(slack_ratio, 9),
            "settings": asdict(settings),
            "format": DRAPE_FORMAT_VERSION,
        },
        sort_keys=True,
    )
    digest = hashlib.sha1(payload.encode()).hexdigest()[:12]
    return f"drape-{layout.grid}-s{slack_ratio:g}-n{settings.cells_per_module}-{digest}"


def user_cache_dir() -> Path:
    base = os.environ.get("MANTAGRID_CACHE_DIR")
    if base:
        return Path(base) / "drapes"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return Path(xdg or Path.home() / ".cache") / "mantagrid" / "drapes"


def shipped_path(key: str) -> Path | None:
    entry = resources.files("mantagrid").joinpath(f"data/drapes/{key}.npz")
    return Path(str(entry)) if entry.is_file() else None


def drape_for(
    layout: Layout,
    slack_ratio: float,
    settings: DrapeSettings = DEFAULT_DRAPE,
    *,
    progress: Callable[[str], None] | None = None,
    cache_dir: Path | None = None,
) -> DrapeShape:
    """The drape of ``layout``'s cloth: shipped, cached, or computed (and cached)."""
    key = drape_key(layout, slack_ratio, settings)
    shipped = shipped_path(key)
    if shipped is not None:
        return DrapeShape.load(shipped)
    folder = cache_dir if cache_dir is not None else user_cache_dir()
    path = folder / f"{key}.npz"
    if path.is_file():
        return DrapeShape.load(path)
    shape = _compute(layout, slack_ratio, settings, progress, cache_dir)
    with contextlib.suppress(OSError):  # a read-only cache: computed again next time
        shape.save(path)
    return shape


def _compute(
    layout: Layout,
    slack_ratio: float,
    settings: DrapeSettings,
    progress: Callable[[str], None] | None,
    cache_dir: Path | None,
) -> DrapeShape:
    mesh = ClothMesh.for_layout(layout, settings.cells_per_module, slack_ratio)
    actuator_xy = np.array([layout.actuator_xy(a) for a in range(layout.n_actuators)])
    initial = None
    n = settings.cells_per_module
    if n >= 12 and n % 2 == 0:  # coarse to fine: start from the drape at half the resolution
        coarse = drape_for(
            layout,
            slack_ratio,
            replace(settings, cells_per_module=n // 2),
            progress=progress,
            cache_dir=cache_dir,
        )
        initial = coarse.resample(n)
    return compute_drape(mesh, actuator_xy, settings, initial=initial, progress=progress)

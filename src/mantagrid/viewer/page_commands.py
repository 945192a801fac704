"""What the page asks of a live run, as plain data, and the click-to-target geometry.

The page's callbacks (viser's threads) only put these on a queue; the simulation thread
takes them between two control periods. No viser here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mantagrid.objects import ObjectSpec


@dataclass(frozen=True)
class TargetCommand:
    """Send object ``name`` to ``target`` (x, y) with the executor."""

    name: str
    target: tuple[float, float]


@dataclass(frozen=True)
class AddCommand:
    """Add ``spec`` to the scene (the platform is reset with every object where it is)."""

    spec: ObjectSpec


@dataclass(frozen=True)
class CompensationCommand:
    """Protect resting objects with the compensation strategy ``strategy`` from now on."""

    strategy: str


ViewerCommand = TargetCommand | AddCommand | CompensationCommand


def ray_to_plane(
    origin: tuple[float, float, float], direction: tuple[float, float, float], z: float
) -> tuple[float, float] | None:
    """Where the ray from ``origin`` along ``direction`` meets the plane at height ``z``
    (None when it runs parallel to it or away from it)."""
    dz = direction[2]
    if abs(dz) < 1e-9:
        return None
    t = (z - origin[2]) / dz
    if not math.isfinite(t) or t < 0.0:
        return None
    return (origin[0] + t * direction[0], origin[1] + t * direction[1])

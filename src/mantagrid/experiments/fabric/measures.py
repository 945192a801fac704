"""What the fabric studies measure on a sheet, each a plain function of a fresh platform.

Every measurement starts from the level platform with the objects placed at module centres
and settled for ``SETTLE_S``; positions are the simulator's truth (no tracker noise), so a
number here is the sheet's, not the tracker's.

- :func:`sag`: how far a module's centre hangs below the actuator tops, bare and under a
  sphere.
- :func:`tilt_to_move`: the tilt (a plane through the whole platform, raised slowly) at
  which a resting object has moved 2 cm.
- :func:`response`: a passive object on M2 of 2x2 while M0 tilts back and forth about its
  boundary with M2 (A0, A1 at ``+a sin``, A3, A4 at ``-a sin``, period 4 s, 12 s): the
  object's RMSE_xy, d_max, d_final against its start.
- :func:`timed_pass`: the time a sphere takes from M0's centre across its boundary with M1
  under a constant pass slope of height ``h`` (the timed rule's first try).
"""

from __future__ import annotations

import math
from typing import Any, Protocol, runtime_checkable

import numpy as np

from mantagrid.experiments.interference.metrics import displacement_metrics
from mantagrid.layout import Layout
from mantagrid.objects import resolve_object
from mantagrid.platform.base import PlacedObject, Platform, Scene

SETTLE_S = 2.0
MOVED_M = 0.02
"""An object has started to move once it is this far from where it rested."""
TILT_RATE_DEG_S = 1.0
RESPONSE_PERIOD_S = 4.0
RESPONSE_DURATION_S = 12.0
PASS_HEIGHT_M = 0.10
PASS_LIMIT_S = 4.0
LOST_EVENTS = ("object_off_platform", "object_below_fabric")


@runtime_checkable
class SurfaceQuery(Protocol):
    """A platform that can say how high its surface is at a point (the fabric can)."""

    def surface_height(self, x: float, y: float) -> float: ...


def _settled(platform: Platform, layout: Layout, obj: str | None, module: int) -> None:
    centre = layout.module_center(module)
    placed = () if obj is None else (PlacedObject(resolve_object(obj), *centre),)
    platform.reset(Scene(placed))
    level = platform.level()
    for _ in range(int(round(SETTLE_S / platform.control_period_s))):
        platform.apply(level)


def _position(platform: Platform, obj: str) -> np.ndarray:
    return np.asarray(platform.true_positions()[resolve_object(obj).name], dtype=float)


def sag(platform: Platform, layout: Layout, with_sphere: bool) -> dict[str, Any]:
    """Depth of module 0's centre below the actuator tops (m), bare or under a sphere."""
    if not isinstance(platform, SurfaceQuery):
        raise TypeError(f"{type(platform).__name__} cannot report its surface height")
    _settled(platform, layout, "sphere" if with_sphere else None, 0)
    height = platform.surface_height(*layout.module_center(0))
    return {"value": platform.limits.rest_height_m - float(height), "unit": "m"}


def tilt_to_move(platform: Platform, layout: Layout, obj: str) -> dict[str, Any]:
    """The platform tilt (deg, about the y axis, raised at ``TILT_RATE_DEG_S``) at which
    ``obj``, resting at M0's centre, is ``MOVED_M`` from where it rested; None when it holds
    up to the steepest tilt the stroke allows."""
    _settled(platform, layout, obj, 0)
    start = _position(platform, obj)
    xs = layout.actuator_positions[:, 0]
    stroke = platform.limits.upper_m
    steepest = math.degrees(math.atan(stroke / max(float(np.max(np.abs(xs))), 1e-9)))
    period = platform.control_period_s
    for k in range(1, int(math.ceil(steepest / TILT_RATE_DEG_S / period)) + 1):
        theta = min(TILT_RATE_DEG_S * k * period, steepest)
        platform.apply(-math.tan(math.radians(theta)) * xs)
        if np.linalg.norm(_position(platform, obj)[:2] - start[:2]) > MOVED_M:
            return {"value": theta, "unit": "deg", "steepest_deg": steepest}
    return {"value": None, "unit": "deg", "steepest_deg": steepest}


def response(platform: Platform, layout: Layout, obj: str, amplitude_m: float) -> dict[str, Any]:
    """The passive ``obj`` on M2 (2x2) while M0 tilts about its boundary with M2."""
    _settled(platform, layout, obj, 2)
    track = [_position(platform, obj)[:2]]
    period = platform.control_period_s
    lost = False
    for k in range(int(round(RESPONSE_DURATION_S / period))):
        s = math.sin(2 * math.pi * k * period / RESPONSE_PERIOD_S)
        command = np.zeros(layout.n_actuators)
        command[[0, 1]] = amplitude_m * s
        command[[3, 4]] = -amplitude_m * s
        observation = platform.apply(command)
        lost = lost or any(e.kind in LOST_EVENTS for e in observation.events)
        track.append(_position(platform, obj)[:2])
    xy = np.array(track)
    left = layout.module_at(float(xy[-1, 0]), float(xy[-1, 1])) != 2
    return {**displacement_metrics(xy), "left_module": left, "lost": lost}


def timed_pass(platform: Platform, layout: Layout, obj: str = "sphere") -> dict[str, Any]:
    """Seconds from the start of a pass slope (M0 towards M1, height ``PASS_HEIGHT_M``)
    until ``obj`` crosses the boundary; None if it has not within ``PASS_LIMIT_S``."""
    _settled(platform, layout, obj, 0)
    src, dst = 0, 1
    command = np.zeros(layout.n_actuators)
    command[list(layout.exclusive_actuators(src, dst))] = PASS_HEIGHT_M
    command[list(layout.shared_actuators(src, dst))] = -PASS_HEIGHT_M
    command[list(layout.exclusive_actuators(dst, src))] = -PASS_HEIGHT_M
    boundary_x = layout.actuator_xy(layout.shared_actuators(src, dst)[0])[0]
    period = platform.control_period_s
    for k in range(1, int(round(PASS_LIMIT_S / period)) + 1):
        platform.apply(command)
        if _position(platform, obj)[0] > boundary_x:
            return {"value": k * period, "unit": "s"}
    return {"value": None, "unit": "s"}

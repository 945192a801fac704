"""Where the surface's well lies under a tilt: what the position controller feeds forward.

A draped module holds an object in a well at its centre. Tilting the module's plane (the
position controller's command, paper eq. 3) moves the well's lowest point downhill; the
controller feeds forward the tilt that puts that point under the target
(``PositionGains.well_shift_m_per_rad``). For the fabric the tuning takes the shift from the
geometry of a point load on a slack cloth (``control.position.well_shift_per_rad``); for
the surface backend the shift is its own shape's, computed here from its parameters.
"""

from __future__ import annotations

import math

import numpy as np

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.surface.params import SurfaceParams
from mantagrid.surface.shape import SurfaceShape

SAMPLES = 4001
"""Points along the module's centre line where the lowest point is searched."""


def well_bottom_offset(params: SurfaceParams, tilt_rad: float, pitch_m: float = 0.5) -> float:
    """How far (m, towards the lower side) the surface's lowest point along a module's
    centre line lies from the centre when the module's plane is tilted by ``tilt_rad``
    about the other axis (its four corners at ``±(pitch / 2) tan(tilt)``)."""
    if not (math.isfinite(tilt_rad) and 0.0 <= tilt_rad < math.pi / 2):
        raise ConfigError(f"tilt {tilt_rad!r} rad must be in [0, pi/2)")
    layout = Layout(1, 1, pitch_m=pitch_m)
    shape = SurfaceShape(layout, params)
    corners_x = layout.actuator_positions[:, 0]
    heights = math.tan(tilt_rad) * corners_x  # the +x side up, the -x side down
    xs = np.linspace(-0.5 * pitch_m, 0.5 * pitch_m, SAMPLES)
    z = np.asarray(shape.sample(xs, np.zeros(1), heights)).reshape(-1)
    return -_lowest(xs, z)


def _lowest(positions: np.ndarray, z: np.ndarray) -> float:
    """The position of the lowest of ``z`` (sampled at the evenly spaced ``positions``),
    refined to the vertex of the parabola through it and its two neighbours."""
    i = int(np.nanargmin(z))
    lowest = float(positions[i])
    if 0 < i < len(positions) - 1:
        left, mid, right = z[i - 1], z[i], z[i + 1]
        curvature = left - 2.0 * mid + right
        if curvature > 0.0:
            lowest += 0.5 * (left - right) / curvature * float(positions[1] - positions[0])
    return lowest


def well_shift_per_rad(
    params: SurfaceParams, pitch_m: float = 0.5, tilt_rad: float = 0.02
) -> float:
    """The surface's well shift per radian of tilt for small tilts (m/rad): the lowest
    point's offset at ``tilt_rad`` over ``tilt_rad``."""
    if not tilt_rad > 0.0:
        raise ConfigError(f"tilt {tilt_rad!r} rad must be positive")
    return well_bottom_offset(params, tilt_rad, pitch_m) / tilt_rad


def twist_signs(corners_xy: np.ndarray) -> np.ndarray:
    """The twist's direction at each corner (module frame): ``sign(x y)``, +1 on the
    diagonal through (+, +) and (−, −), −1 on the other."""
    xy = np.asarray(corners_xy, dtype=float).reshape(-1, 2)
    return np.asarray(np.sign(xy[:, 0] * xy[:, 1]), dtype=np.float64)


def diagonal_well_bottom(
    params: SurfaceParams,
    tilt_rad: float,
    twist_m: float,
    pitch_m: float = 0.5,
    stroke_m: float = 0.2,
) -> float:
    """How far along each axis (m) the lowest point of a module's diagonal lies from the
    centre towards the (+, +) corner when the module's plane is tilted by ``tilt_rad`` about
    both axes (the plane of eq. 3 falling towards that corner) and twisted by ``twist_m``
    (the corners of that diagonal lowered by it, the other two raised), every command
    clipped to ``±stroke_m``."""
    if not (math.isfinite(tilt_rad) and 0.0 <= tilt_rad < math.pi / 2):
        raise ConfigError(f"tilt {tilt_rad!r} rad must be in [0, pi/2)")
    if not (math.isfinite(twist_m) and twist_m >= 0.0):
        raise ConfigError(f"twist {twist_m!r} m must be at least 0")
    layout = Layout(1, 1, pitch_m=pitch_m)
    shape = SurfaceShape(layout, params)
    corners = layout.actuator_positions
    slope = math.tan(tilt_rad)
    plane = -slope * (corners[:, 0] + corners[:, 1])  # the (+, +) corner lowest
    heights = np.clip(plane - twist_m * twist_signs(corners), -stroke_m, stroke_m)
    along = np.linspace(-0.5 * pitch_m, 0.5 * pitch_m, SAMPLES)
    z, on_sheet = shape.height(along, along, heights)
    return _lowest(along, np.where(on_sheet, np.asarray(z, dtype=float), np.nan))


def twist_curve(
    params: SurfaceParams,
    tilt_rad: float,
    twists_m: tuple[float, ...],
    pitch_m: float = 0.5,
    stroke_m: float = 0.2,
) -> list[tuple[float, float]]:
    """``(offset m, twist m)`` pairs: under the tilt ``tilt_rad`` on both axes (the
    steepest the controller commands), the twist that puts the diagonal's lowest point
    ``offset`` along each axis from the centre; the first pair is the plane's own reach
    (twist 0). ``twists_m``: increasing, positive."""
    if any(b <= a for a, b in zip((0.0, *twists_m), twists_m, strict=False)):
        raise ConfigError(f"twists {twists_m!r} must be positive and increasing")
    return [
        (float(diagonal_well_bottom(params, tilt_rad, t, pitch_m, stroke_m)), float(t))
        for t in (0.0, *twists_m)
    ]


def reachable_well_bottoms(
    params: SurfaceParams,
    pitch_m: float = 0.5,
    stroke_m: float = 0.2,
    steps: int = 41,
    twists_m: tuple[float, ...] = (0.0,),
) -> np.ndarray:
    """The lowest points (module frame, ``(k, 2)`` metres) of a module's surface over a grid
    of ``steps`` × ``steps`` plane tilts within the stroke: the corners at
    ``slope_x x_i + slope_y y_i`` clipped to ``±stroke``, both slopes up to the largest a
    stroke allows (``2 stroke / pitch``). Where a target lies far from all of them, no plane
    tilt puts the well under it (the draped sheet's static workspace). ``twists_m``: each
    plane also with each of these twists, of either sign, added (:func:`twist_signs`) before
    the clip: the workspace of the position controller's twist."""
    if steps < 2:
        raise ConfigError(f"steps {steps!r} must be at least 2")
    if not twists_m or any(not (math.isfinite(t) and t >= 0.0) for t in twists_m):
        raise ConfigError(f"twists {twists_m!r} must be finite and at least 0")
    layout = Layout(1, 1, pitch_m=pitch_m)
    shape = SurfaceShape(layout, params)
    corners = layout.actuator_positions
    limit = 2.0 * stroke_m / pitch_m
    xs = np.linspace(-0.5 * pitch_m, 0.5 * pitch_m, 101)
    signs = twist_signs(corners)
    twists = sorted({s * t for t in twists_m for s in (1.0, -1.0)})
    bottoms = []
    for slope_x in np.linspace(-limit, limit, steps):
        for slope_y in np.linspace(-limit, limit, steps):
            plane = slope_x * corners[:, 0] + slope_y * corners[:, 1]
            for twist in twists:
                heights = np.clip(plane - twist * signs, -stroke_m, stroke_m)
                z = np.asarray(shape.sample(xs, xs, heights))
                row, col = np.unravel_index(int(np.nanargmin(z)), z.shape)
                bottoms.append((xs[col], xs[row]))
    return np.array(bottoms)


def distance_to_workspace(bottoms: np.ndarray, offset_xy: tuple[float, float]) -> float:
    """How far (m) a point of a module (its offset from the centre) lies from the nearest of
    ``bottoms`` (:func:`reachable_well_bottoms`)."""
    return float(np.min(np.hypot(bottoms[:, 0] - offset_xy[0], bottoms[:, 1] - offset_xy[1])))

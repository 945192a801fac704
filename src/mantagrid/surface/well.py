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
    i = int(np.nanargmin(z))
    x_min = float(xs[i])
    if 0 < i < SAMPLES - 1:  # the vertex of the parabola through the three lowest samples
        left, mid, right = z[i - 1], z[i], z[i + 1]
        curvature = left - 2.0 * mid + right
        if curvature > 0.0:
            x_min += 0.5 * (left - right) / curvature * float(xs[1] - xs[0])
    return float(-x_min)


def well_shift_per_rad(
    params: SurfaceParams, pitch_m: float = 0.5, tilt_rad: float = 0.02
) -> float:
    """The surface's well shift per radian of tilt for small tilts (m/rad): the lowest
    point's offset at ``tilt_rad`` over ``tilt_rad``."""
    if not tilt_rad > 0.0:
        raise ConfigError(f"tilt {tilt_rad!r} rad must be positive")
    return well_bottom_offset(params, tilt_rad, pitch_m) / tilt_rad


def reachable_well_bottoms(
    params: SurfaceParams, pitch_m: float = 0.5, stroke_m: float = 0.2, steps: int = 41
) -> np.ndarray:
    """The lowest points (module frame, ``(k, 2)`` metres) of a module's surface over a grid
    of ``steps`` × ``steps`` plane tilts within the stroke: the corners at
    ``slope_x x_i + slope_y y_i`` clipped to ``±stroke``, both slopes up to the largest a
    stroke allows (``2 stroke / pitch``). Where a target lies far from all of them, no plane
    tilt puts the well under it (the draped sheet's static workspace)."""
    if steps < 2:
        raise ConfigError(f"steps {steps!r} must be at least 2")
    layout = Layout(1, 1, pitch_m=pitch_m)
    shape = SurfaceShape(layout, params)
    corners = layout.actuator_positions
    limit = 2.0 * stroke_m / pitch_m
    xs = np.linspace(-0.5 * pitch_m, 0.5 * pitch_m, 101)
    bottoms = []
    for slope_x in np.linspace(-limit, limit, steps):
        for slope_y in np.linspace(-limit, limit, steps):
            heights = np.clip(
                slope_x * corners[:, 0] + slope_y * corners[:, 1], -stroke_m, stroke_m
            )
            z = np.asarray(shape.sample(xs, xs, heights))
            row, col = np.unravel_index(int(np.nanargmin(z)), z.shape)
            bottoms.append((xs[col], xs[row]))
    return np.array(bottoms)


def distance_to_workspace(bottoms: np.ndarray, offset_xy: tuple[float, float]) -> float:
    """How far (m) a point of a module (its offset from the centre) lies from the nearest of
    ``bottoms`` (:func:`reachable_well_bottoms`)."""
    return float(np.min(np.hypot(bottoms[:, 0] - offset_xy[0], bottoms[:, 1] - offset_xy[1])))

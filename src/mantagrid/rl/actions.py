"""Actions of the learning environments, as actuator commands (pure).

* ``heights``: one command per actuator, metres from the rest height, bounded by the stroke;
* ``tilt``: ``(θ_zx, θ_zy)`` in radians, bounded by the position controller's
  ``max_tilt_rad`` (20°), for one module. It is mapped to the module's four corner heights
  as the geometric position controller (:mod:`mantagrid.control.position`) does: the plane
  of the paper's eq. (3), ``a_i = (n_x x_i + n_y y_i) / n_z`` with
  ``n = (sin θ_zx, sin θ_zy, cos θ_zx)`` and ``(x_i, y_i)`` the corners relative to the
  module centre, without the controller's dither; a positive ``θ_zx`` raises the +x corners
  (so an object rolls towards −x). The platform clamps to the stroke.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from mantagrid.control.position import PositionGains, tilt_commands
from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.platform.base import FloatArray

ActionKind = Literal["heights", "tilt"]
ACTION_KINDS: tuple[ActionKind, ...] = ("heights", "tilt")
MAX_TILT_RAD = PositionGains().max_tilt_rad
"""Bound of a tilt action per axis: the position controller's default tilt limit (20°)."""


def check_action_kind(action: str) -> ActionKind:
    if action not in ACTION_KINDS:
        raise ConfigError(f"action {action!r}: choose {' or '.join(ACTION_KINDS)}")
    return action


def corners_xy(layout: Layout, module: int) -> FloatArray:
    """(4, 2) corners of ``module`` relative to its centre, in ``actuators_of`` order."""
    cx, cy = layout.module_center(module)
    return np.array(
        [(x - cx, y - cy) for x, y in (layout.actuator_xy(a) for a in layout.actuators_of(module))]
    )


def tilt_corner_heights(
    layout: Layout, module: int, theta_zx: float, theta_zy: float
) -> dict[int, float]:
    """{actuator: command} of ``module``'s four corners for a tilt, as the position
    controller maps it (no dither, not clipped)."""
    if not (math.isfinite(theta_zx) and math.isfinite(theta_zy)):
        raise ConfigError(f"tilt ({theta_zx!r}, {theta_zy!r}) must be finite")
    heights = tilt_commands(theta_zx, theta_zy, corners_xy(layout, module))
    return {a: float(h) for a, h in zip(layout.actuators_of(module), heights, strict=True)}

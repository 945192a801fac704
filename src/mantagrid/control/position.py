"""Geometric PID position control of one object inside one module (paper §III-B).

At each control step (10 Hz) the error between the target and the object, in the module's
own frame, goes through a PID per axis that gives two tilt angles ``θ_zx`` and ``θ_zy``.
They define the surface normal and a plane through ``r0 = (0, 0, z0)``::

    n   = (sin θ_zx, sin θ_zy, cos θ_zx)
    z_i = (z0 n_z − n_x x_i − n_y y_i) / n_z
    a_i = (z0 − z_i) + α δ_i,   δ_i ~ U(−1, 1)

where ``(x_i, y_i)`` are the module's four actuators relative to its centre and ``a_i`` are
the commands (metres from the rest height), clipped to the stroke. These are the paper's
equations as written (its ``n`` is not normalised and uses ``cos θ_zx`` for ``n_z``); note
that ``z0`` cancels: ``a_i = (n_x x_i + n_y y_i) / n_z``.

Sign. The paper leaves it implicit. A positive ``θ_zx`` raises the actuators at positive
``x_i``, so the surface falls towards −x and an object accelerates towards −x. To drive the
object towards the target the tilt is therefore the *negative* of the PID output on the error
``e = p_d − p``: ``θ = −(K_p e + K_i ∫e dt + K_d d(e)/dt)``.

Control-engineering details the paper does not spell out:

* derivative on the measurement (not the error), so a new target gives no derivative kick,
  through a first-order low-pass filter (time constant ``derivative_filter_s``);
* anti-windup by conditional integration: the integral stops growing while the output is
  saturated in the direction the error pushes it, and it is clamped to ``integral_limit_rad``;
* the tilt is limited to ``max_tilt_rad`` per axis before the plane is formed, and the
  commands are clipped to the stroke afterwards (with the dither inside the clip).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, field_validator

from mantagrid.configuration import ConfigModel
from mantagrid.errors import ControlError
from mantagrid.layout import Layout

Z0_M = 1.5
"""The paper's reference height of the plane."""


class PositionGains(ConfigModel):
    """PID gains and limits of the position controller for one object class.

    Units: ``kp`` rad per metre of error, ``ki`` rad per metre·second, ``kd`` rad per metre/s.
    """

    kp: float = Field(1.2, ge=0.0)
    ki: float = Field(0.6, ge=0.0)
    kd: float = Field(0.8, ge=0.0)
    max_tilt_rad: float = Field(math.radians(20.0), gt=0.0, lt=math.pi / 2)
    integral_limit_rad: float = Field(math.radians(15.0), ge=0.0)
    derivative_filter_s: float = Field(0.05, ge=0.0)
    dither_m: float = Field(0.002, ge=0.0, description="α: amplitude of the uniform dither")
    max_tilt_rate_rad_s: float = Field(
        math.radians(60.0),
        ge=0.0,
        description="slew limit of each tilt angle: a breakaway meets no sudden steep slope",
    )
    well_curve: list[tuple[float, float]] | None = Field(
        None,
        description=(
            "(tilt rad, well shift m) pairs, both increasing from (0, 0): where set, the "
            "feedforward is the tilt this curve gives for the target's offset (linear "
            "between the pairs, the last tilt beyond them) instead of the offset over "
            "well_shift_m_per_rad: a draped surface's well moves faster than linearly under "
            "large tilts (mantagrid.surface.well.well_bottom_offset)"
        ),
    )
    twist_curve: list[tuple[float, float]] | None = Field(
        None,
        description=(
            "(offset m, twist m) pairs, offsets increasing, twists increasing from 0 at the "
            "first: where set and the target lies at least the first offset from the "
            "module's centre on both axes, the two corners of the target's diagonal are "
            "lowered and the other two raised by the twist this curve gives for the smaller "
            "offset (linear between the pairs, the last twist beyond them): no plane puts a "
            "draped well near a corner (mantagrid.surface.well.twist_curve)"
        ),
    )
    well_shift_m_per_rad: float = Field(
        0.0,
        ge=0.0,
        description=(
            "how far a draped sheet's well moves per radian of tilt (well_shift_per_rad); "
            "set, the tilt that holds the target's offset from the module's centre is fed "
            "forward and the PID corrects around it; 0: no well (a taut sheet)"
        ),
    )

    @field_validator("well_curve")
    @classmethod
    def _increasing(
        cls, curve: list[tuple[float, float]] | None
    ) -> list[tuple[float, float]] | None:
        if curve is None:
            return None
        previous = (0.0, 0.0)
        for tilt, shift in curve:
            if not (
                math.isfinite(tilt)
                and math.isfinite(shift)
                and tilt > previous[0]
                and shift > previous[1]
            ):
                raise ValueError(
                    "well_curve: (tilt, shift) pairs must both increase from (0, 0), "
                    f"got {tilt!r}, {shift!r} after {previous!r}"
                )
            previous = (tilt, shift)
        return curve

    @field_validator("twist_curve")
    @classmethod
    def _twist_increasing(
        cls, curve: list[tuple[float, float]] | None
    ) -> list[tuple[float, float]] | None:
        if curve is None:
            return None
        if not curve or curve[0][1] != 0.0:
            raise ValueError("twist_curve: its first pair must have twist 0 (the plane's reach)")
        for (offset, twist), (next_offset, next_twist) in itertools.pairwise(curve):
            if not (next_offset > offset >= 0.0 and next_twist > twist):
                raise ValueError(
                    "twist_curve: (offset, twist) pairs must both increase, got "
                    f"{(next_offset, next_twist)!r} after {(offset, twist)!r}"
                )
        return curve


# Defaults per object class, tuned on the simulated 2x2 fabric (docs/control.md). Objects that
# roll (sphere, apple, egg, lying cylinder) need less tilt and more damping than objects that
# slide (cube, puck, dice), which must overcome static friction first.
_ROLLING = PositionGains()
_SLIDING = PositionGains(kp=1.4, ki=0.8, kd=0.8, max_tilt_rad=math.radians(18.0))
DEFAULT_GAINS: Mapping[str, PositionGains] = {
    "sphere": _ROLLING,
    "apple": _ROLLING,
    "egg": _ROLLING,
    "cylinder": _ROLLING,
    "cube": _SLIDING,
    "puck": _SLIDING,
    "dice": _SLIDING,
}


def gains_for(object_name: str) -> PositionGains:
    """The default gains of a catalogue object (the sphere's for unknown objects)."""
    return DEFAULT_GAINS.get(object_name, _ROLLING)


def well_shift_per_rad(slack_ratio: float, span_m: float) -> float:
    """How far the bottom of a draped module's well moves per radian of tilt (m/rad).

    A heavy object on a slack, inextensible cloth of length ``L = slack · s`` hung between
    two supports ``s`` apart rests where the two straight pieces of cloth make equal angles
    ``φ`` with the vertical (the lowest point of the ellipse whose foci are the supports):
    ``sin φ = s / L``. Raising one support by ``h`` moves that point away from it by
    ``h tan φ / 2``; a plane tilt ``θ`` raises it by ``s tan θ``, so for small tilts the
    well moves ``(s / 2) tan φ`` per radian. A taut sheet (slack 1) has no well: infinite.
    """
    if not (math.isfinite(slack_ratio) and slack_ratio >= 1.0):
        raise ControlError(f"slack ratio {slack_ratio!r} must be at least 1")
    if not (math.isfinite(span_m) and span_m > 0.0):
        raise ControlError(f"span {span_m!r} m must be positive")
    if slack_ratio == 1.0:
        return math.inf
    sin_phi = 1.0 / slack_ratio
    return 0.5 * span_m * sin_phi / math.sqrt(1.0 - sin_phi * sin_phi)


def plane_normal(theta_zx: float, theta_zy: float) -> tuple[float, float, float]:
    """The paper's (unnormalised) surface normal for two tilt angles."""
    return (math.sin(theta_zx), math.sin(theta_zy), math.cos(theta_zx))


def plane_heights(
    theta_zx: float, theta_zy: float, corners_xy: NDArray[np.float64], z0_m: float = Z0_M
) -> NDArray[np.float64]:
    """Heights ``z_i`` of the plane at the corner points (module frame), paper eq. (3)."""
    n_x, n_y, n_z = plane_normal(theta_zx, theta_zy)
    xy = np.asarray(corners_xy, dtype=float).reshape(-1, 2)
    heights = (z0_m * n_z - n_x * xy[:, 0] - n_y * xy[:, 1]) / n_z
    return np.asarray(heights, dtype=np.float64)


def tilt_commands(
    theta_zx: float,
    theta_zy: float,
    corners_xy: NDArray[np.float64],
    z0_m: float = Z0_M,
) -> NDArray[np.float64]:
    """Noise-free commands ``a_i = z0 − z_i`` for the corners (metres from rest)."""
    return z0_m - plane_heights(theta_zx, theta_zy, corners_xy, z0_m)


@dataclass
class _AxisState:
    integral: float = 0.0
    filtered_derivative: float = 0.0
    last_output: float = 0.0
    last_measurement: float | None = None


@dataclass
class PositionStep:
    """What one controller step decided (for logs and tests)."""

    commands: dict[int, float]
    """Actuator id → command (metres from rest), dither and clipping included."""
    theta_zx: float
    theta_zy: float
    error_xy: tuple[float, float]
    saturated: bool
    twist_m: float = 0.0
    """The twist added to the plane (signed: positive lowers the (+, +) diagonal)."""


@dataclass
class PositionController:
    """PID position control of one module's four actuators.

    ``step`` takes the object's and the target's platform-frame xy and returns the commands
    of the module's actuators only (the caller keeps every other actuator as it was).
    """

    layout: Layout
    module: int
    gains: PositionGains = field(default_factory=PositionGains)
    period_s: float = 0.1
    stroke_m: tuple[float, float] = (-0.2, 0.2)
    z0_m: float = Z0_M
    seed: int = 0
    stuck_m: Mapping[int, float] = field(default_factory=dict)
    """Dead actuators (any of the layout's) and the height each is stuck at: the plane is
    fitted through a dead corner of this module and the live corners follow it."""

    def __post_init__(self) -> None:
        self.layout.module_rc(self.module)  # raises for an unknown module
        if not (math.isfinite(self.period_s) and self.period_s > 0.0):
            raise ControlError(f"control period {self.period_s!r} s must be positive")
        low, high = self.stroke_m
        if not low < 0.0 < high:
            raise ControlError(f"stroke {self.stroke_m!r} must satisfy lower < 0 < upper")
        self.actuators: tuple[int, ...] = self.layout.actuators_of(self.module)
        cx, cy = self.layout.module_center(self.module)
        self.corners_xy = np.array(
            [(x - cx, y - cy) for x, y in (self.layout.actuator_xy(a) for a in self.actuators)]
        )
        xy = self.corners_xy
        self._twist_signs = np.sign(xy[:, 0] * xy[:, 1])
        self._rng = np.random.default_rng(self.seed)
        self._axes = (_AxisState(), _AxisState())
        dead = [i for i, a in enumerate(self.actuators) if a in self.stuck_m]
        if len(dead) > 1:
            names = ", ".join(f"A{self.actuators[i]}" for i in dead)
            raise ControlError(
                f"M{self.module} cannot be positioned: its corners {names} are dead (a plane "
                "of any tilt needs three live corners and at most one fixed one)"
            )
        self._dead_corner: int | None = dead[0] if dead else None

    def reset(self) -> None:
        """Forget the integral and derivative state (for instance after a hand-over)."""
        self._axes = (_AxisState(), _AxisState())

    def with_gains(self, gains: PositionGains) -> PositionController:
        return replace(self, gains=gains)

    def tilt(
        self, position_xy: tuple[float, float], target_xy: tuple[float, float]
    ) -> tuple[float, float, bool]:
        """Advance the PID one period; return ``(θ_zx, θ_zy, saturated)``."""
        g = self.gains
        dt = self.period_s
        feedforward = self.well_feedforward(target_xy)
        alpha = dt / (g.derivative_filter_s + dt) if g.derivative_filter_s > 0 else 1.0
        thetas = []
        saturated = False
        for axis, state in enumerate(self._axes):
            measurement = float(position_xy[axis])
            error = float(target_xy[axis]) - measurement
            if state.last_measurement is None:
                rate = 0.0
            else:
                rate = (measurement - state.last_measurement) / dt
            state.last_measurement = measurement
            state.filtered_derivative += alpha * (rate - state.filtered_derivative)
            # derivative on the measurement: d(e)/dt = −d(p)/dt for a fixed target
            unsaturated = (
                feedforward[axis]
                + g.kp * error
                + g.ki * state.integral
                - g.kd * state.filtered_derivative
            )
            candidate = state.integral + error * dt
            pushes_further = (unsaturated > g.max_tilt_rad and error > 0) or (
                unsaturated < -g.max_tilt_rad and error < 0
            )
            if not pushes_further:
                state.integral = candidate
            if g.ki > 0:
                limit = g.integral_limit_rad / g.ki
                state.integral = min(max(state.integral, -limit), limit)
            output = (
                feedforward[axis]
                + g.kp * error
                + g.ki * state.integral
                - g.kd * state.filtered_derivative
            )
            if abs(output) > g.max_tilt_rad:
                saturated = True
                output = math.copysign(g.max_tilt_rad, output)
            max_change = g.max_tilt_rate_rad_s * dt
            output = min(
                state.last_output + max_change, max(state.last_output - max_change, output)
            )
            state.last_output = output
            thetas.append(-output)
        return thetas[0], thetas[1], saturated

    def well_feedforward(self, target_xy: tuple[float, float]) -> tuple[float, float]:
        """The PID's output (before the sign flip) that puts a draped well's bottom under the
        target: the tilt of ``well_curve`` for its offset from the module's centre, or the
        offset over ``well_shift_m_per_rad``."""
        cx, cy = self.layout.module_center(self.module)
        offsets = (float(target_xy[0]) - cx, float(target_xy[1]) - cy)
        curve = self.gains.well_curve
        if curve:
            tilts = [0.0] + [t for t, _ in curve]
            shifts = [0.0] + [d for _, d in curve]
            ax, ay = (math.copysign(float(np.interp(abs(d), shifts, tilts)), d) for d in offsets)
            return (ax, ay)
        shift = self.gains.well_shift_m_per_rad
        if shift <= 0.0 or not math.isfinite(shift):
            return (0.0, 0.0)
        return (offsets[0] / shift, offsets[1] / shift)

    def twist_feedforward(self, target_xy: tuple[float, float]) -> float:
        """The twist for a target (metres, signed: positive lowers the corners on the
        diagonal through (+, +) and raises the others): ``twist_curve``'s for the smaller of
        the target's two offsets from the centre, towards the target's corner; 0 without a
        curve or for a target nearer the centre than the curve's first offset."""
        curve = self.gains.twist_curve
        if not curve:
            return 0.0
        cx, cy = self.layout.module_center(self.module)
        ox, oy = float(target_xy[0]) - cx, float(target_xy[1]) - cy
        reach = min(abs(ox), abs(oy))
        if reach <= curve[0][0]:
            return 0.0
        twist = float(np.interp(reach, [o for o, _ in curve], [t for _, t in curve]))
        return math.copysign(twist, ox * oy)

    def plane_commands(
        self, theta_zx: float, theta_zy: float, twist_m: float = 0.0
    ) -> NDArray[np.float64]:
        """The corners' commands for a tilt: the paper's plane (eq. 3) plus ``twist_m``
        (:meth:`twist_feedforward`), or with a dead corner the same shape through that
        corner's stuck height."""
        raw = tilt_commands(theta_zx, theta_zy, self.corners_xy, self.z0_m)
        if twist_m:
            raw = raw - twist_m * self._twist_signs
        if self._dead_corner is not None:
            raw = raw + (self.stuck_m[self.actuators[self._dead_corner]] - raw[self._dead_corner])
        return raw

    def step(
        self, position_xy: tuple[float, float], target_xy: tuple[float, float]
    ) -> PositionStep:
        """One control step: PID → tilt → plane → dithered, clipped commands."""
        theta_zx, theta_zy, saturated = self.tilt(position_xy, target_xy)
        twist = self.twist_feedforward(target_xy)
        raw = self.plane_commands(theta_zx, theta_zy, twist)
        noise = self.gains.dither_m * self._rng.uniform(-1.0, 1.0, size=raw.shape)
        low, high = self.stroke_m
        commands = np.clip(raw + noise, low, high)
        if self._dead_corner is not None:
            commands[self._dead_corner] = raw[self._dead_corner]  # it does not move anyway
        return PositionStep(
            commands={a: float(c) for a, c in zip(self.actuators, commands, strict=True)},
            theta_zx=theta_zx,
            theta_zy=theta_zy,
            error_xy=(
                float(target_xy[0]) - float(position_xy[0]),
                float(target_xy[1]) - float(position_xy[1]),
            ),
            saturated=saturated,
            twist_m=twist,
        )

"""Where the contact tiles go during one control period, computed before it is stepped.

The surface backend steps MuJoCo many times per control period (10 by default). Placing the
tiles from Python before every ``mj_step`` costs more than the step itself on small scenes,
so the whole period is planned at once:

- **Heights.** During a period the actuators follow a constant command through a
  first-order lag, so after step ``j`` they are ``target + (h0 - target) d^(j+1)``
  (``d = 1 - alpha``): a straight path in height space.
- **Surface.** The sags and the polynomial coefficients of the surface
  (:mod:`mantagrid.surface.polynomial`) of every step of the period come from one batched
  computation over those heights, exactly as the step-by-step placement would compute
  them, and the surface's rise from the change of the coefficients between steps. A
  period whose command equals the heights keeps one surface.
- **Objects.** The tile of an object goes under where the object will be: its position
  extrapolated with its velocity and acceleration at the period's start. A plane tile is
  infinite for MuJoCo's collisions, so a prediction that is off by ``e`` tilts the plane
  by the surface's curvature times ``e`` and shifts its height by half the curvature times
  ``e^2``. Tests compare this with placing every tile at the object's actual position
  every step.
- **Rising surfaces.** A tile is a mocap body whose velocity MuJoCo does not see: under a
  surface rising at ``w`` the soft contact lets an object sink until its spring-damper
  pushes at that speed, about ``2 tau w`` for a critically damped contact of time constant
  ``tau`` (MuJoCo holds ``tau`` at no less than two physics steps). The tile is raised by
  ``rise_lead_s`` times the rise, so that the object rides at its resting gap (the
  backend's setting, 3.2 steps, was measured so: within 0.3 mm at 0.1 and 0.3 m/s).

Pure numpy (no MuJoCo): the platform applies the plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mantagrid.platform.actuator_speed import lag_path
from mantagrid.surface.carry import carry_directions
from mantagrid.surface.polynomial import patch_coefficients, patch_values
from mantagrid.surface.shape import FloatArray, SurfaceShape

PARKED_Z = -10.0
"""Height of a tile whose object is off the sheet (far below everything)."""


def tilt_quaternions(
    grad_x: FloatArray, grad_y: FloatArray, inv_norm: FloatArray | None = None
) -> FloatArray:
    """(n, 4) unit quaternions (w, x, y, z) turning +z onto the normal of z = f(x, y)
    whose gradient is (grad_x, grad_y); ``inv_norm`` = 1 / |(-gx, -gy, 1)| if known."""
    if inv_norm is None:
        inv_norm = 1.0 / np.sqrt(1.0 + grad_x * grad_x + grad_y * grad_y)
    w = 1.0 + inv_norm  # the half-way quaternion (1 + n.z, z x n), of length sqrt(2 w)
    scale = 1.0 / np.sqrt(2.0 * w)
    quat = np.zeros((np.size(w), 4))
    quat[:, 0] = w * scale
    quat[:, 1] = grad_y * inv_norm * scale
    quat[:, 2] = -grad_x * inv_norm * scale
    return quat


def along_surface(grad_x: FloatArray, grad_y: FloatArray, cloth: FloatArray) -> FloatArray:
    """(n, 3): the horizontal cloth velocities ``cloth`` (n, 2) lifted onto the surface of
    gradient (grad_x, grad_y) (the cloth moves along it, not through it)."""
    return np.column_stack([cloth, grad_x * cloth[:, 0] + grad_y * cloth[:, 1]])


@dataclass(frozen=True)
class TilePlan:
    """The tiles of one period, step by step, and the actuators at its end."""

    positions: FloatArray
    """(steps, objects, 3) mocap positions, set before each step."""
    quaternions: FloatArray
    """(steps, objects, 4) mocap orientations."""
    end_heights: FloatArray
    """Actuator heights after the last step (relative to rest)."""
    end_rates: FloatArray
    """Actuator rates during the last step (m/s)."""
    cloth: FloatArray | None = None
    """(steps, objects, 3) velocity of the cloth under each object, along the surface (its
    sideways motion), None when the surface has none."""


class TilePlanner:
    """Plans the tiles of whole control periods on one surface (keeps the surface of the
    last heights between periods)."""

    def __init__(
        self,
        shape: SurfaceShape,
        timestep_s: float,
        alpha: float,
        tile_offset_m: float,
        rise_lead_s: float,
        max_acceleration: float = 9.81,
    ) -> None:
        self.shape = shape
        self.carry_gain = shape.params.cloth_carry_gain
        self.carry_length_m = shape.params.cloth_carry_length_m
        self.timestep_s = timestep_s
        self.alpha = alpha
        self.tile_offset_m = tile_offset_m
        self.rise_lead_s = rise_lead_s
        self.max_acceleration = max_acceleration
        self._coeff_heights: FloatArray | None = None
        self._coeffs = np.zeros((shape.layout.n_modules, 3, 3))
        self._schedules: dict[int, tuple[FloatArray, FloatArray]] = {}

    def reset(self) -> None:
        self._coeff_heights = None

    def coefficients(self, heights: FloatArray) -> FloatArray:
        """The surface's (modules, 3, 3) polynomial coefficients for ``heights``."""
        if self._coeff_heights is None or not np.array_equal(heights, self._coeff_heights):
            self._coeffs = patch_coefficients(self.shape, heights, self.shape.sags(heights))
            self._coeff_heights = heights.copy()
        return self._coeffs

    def plan(
        self,
        heights: FloatArray,
        target: FloatArray,
        steps: int,
        position: FloatArray,
        velocity: FloatArray,
        acceleration: FloatArray,
        references: FloatArray | None = None,
    ) -> TilePlan:
        """The tiles for ``steps`` physics steps from actuator ``heights`` towards ``target``,
        for objects at ``position`` (n, 3) moving at ``velocity`` and ``acceleration``.
        With ``references`` ((steps, actuators), a speed-limited reference:
        :mod:`mantagrid.platform.actuator_speed`) the lag follows those instead of
        ``target``."""
        keep, t = self._schedule(steps)
        step_heights, still = self._height_path(heights, target, keep, references)
        end_heights = step_heights[-1]
        before_last = step_heights[-2] if steps > 1 else heights
        end_rates = (end_heights - before_last) * (1.0 / self.timestep_s)
        n = position.shape[0]
        if n == 0:
            return TilePlan(
                np.zeros((steps, 0, 3)), np.zeros((steps, 0, 4)), end_heights, end_rates
            )
        xy = self._predicted(position, velocity, acceleration, t)
        if still:  # at rest: one surface for the whole period
            surface = np.stack([self.coefficients(heights), np.zeros_like(self._coeffs)], axis=1)
            values, out_x, out_y = patch_values(self.shape, surface, xy[:, 0], xy[:, 1])
        else:
            # the surface of every step exactly, and its change over the step (the rise)
            path = np.concatenate([heights[None], step_heights])
            coeffs = patch_coefficients(self.shape, path, self.shape.sags_batch(path))
            per_step = np.stack([coeffs[1:], np.diff(coeffs, axis=0)], axis=2)
            block = np.repeat(np.arange(steps), n)
            values, out_x, out_y = patch_values(self.shape, per_step, xy[:, 0], xy[:, 1], block)
            self._coeffs = coeffs[-1]
            self._coeff_heights = end_heights.copy()
        inv_pitch = 1.0 / self.shape.layout.pitch_m
        z, grad_x, grad_y, on_sheet = self.shape.apply_margin(
            values[0, 0],
            values[0, 1] * inv_pitch,
            values[0, 2] * -inv_pitch,
            out_x,
            out_y,
        )
        rise = values[1, 0] * (1.0 / self.timestep_s)
        lift = self.tile_offset_m + self.rise_lead_s * np.maximum(rise, 0.0)
        positions = np.empty((steps * n, 3))
        positions[:, :2] = xy
        positions[:, 2] = np.where(on_sheet, z + lift, PARKED_Z)
        quaternions = tilt_quaternions(grad_x, grad_y)
        cloth = None
        if self.carry_gain > 0.0:
            if still:
                cloth = np.zeros((steps, n, 3))
            else:
                # the cloth's motion per metre of rise where each object is at the period's
                # start (it varies over half a metre; an object moves centimetres in a
                # period), times each step's rates
                weights = carry_directions(
                    self.shape.layout, position[:, 0], position[:, 1], self.carry_length_m
                )
                rates = np.diff(path, axis=0) * (self.carry_gain / self.timestep_s)
                # (steps, actuators) @ (actuators, objects * 2): one matrix product (an
                # einsum over the same axes cost 8x as much on 9x9 with 81 objects)
                actuators = weights.shape[1]
                by_actuator = weights.transpose(1, 0, 2).reshape(actuators, -1)
                horizontal = (rates @ by_actuator).reshape(-1, 2)
                horizontal *= on_sheet[:, None]
                cloth = along_surface(grad_x, grad_y, horizontal).reshape(steps, n, 3)
        return TilePlan(
            positions.reshape(steps, n, 3),
            quaternions.reshape(steps, n, 4),
            end_heights,
            end_rates,
            cloth,
        )

    def _height_path(
        self,
        heights: FloatArray,
        target: FloatArray,
        keep: FloatArray,
        references: FloatArray | None,
    ) -> tuple[FloatArray, bool]:
        """(steps, actuators) heights after each step, and whether they stay where they
        are: the lag towards ``target`` (``keep``: the share still to go after each step),
        or towards each step's speed-limited ``references``."""
        if references is None:
            path: FloatArray = target + (heights - target) * keep[:, None]
            return path, bool(np.array_equal(target, heights))
        still = np.array_equal(references[0], heights) and np.array_equal(references[-1], heights)
        return lag_path(heights, references, self.alpha), bool(still)

    def _schedule(self, steps: int) -> tuple[FloatArray, FloatArray]:
        """For a period of ``steps`` steps: the share of the height change still to go after
        each step, and the time of each step from the period's start (cached: they depend
        on ``steps`` only)."""
        if steps not in self._schedules:
            keep = (1.0 - self.alpha) ** np.arange(1, steps + 1, dtype=np.float64)
            self._schedules[steps] = (keep, np.arange(steps, dtype=np.float64) * self.timestep_s)
        return self._schedules[steps]

    def _predicted(
        self, position: FloatArray, velocity: FloatArray, acceleration: FloatArray, t: FloatArray
    ) -> FloatArray:
        """(steps * objects, 2): where each object will be at each step, extrapolated from its
        velocity and its acceleration in the plane (bounded by ``max_acceleration``)."""
        accel = acceleration[:, :2]
        norm = np.sqrt(np.einsum("ij,ij->i", accel, accel))
        accel = accel * np.minimum(1.0, self.max_acceleration / np.maximum(norm, 1e-12))[:, None]
        xy: FloatArray = (
            position[None, :, :2]
            + velocity[None, :, :2] * t[:, None, None]
            + 0.5 * accel[None] * (t * t)[:, None, None]
        )
        return xy.reshape(-1, 2)

"""A deterministic, MuJoCo-free backend for fast tests of the layers above the Platform seam.

The model is deliberately simple but physically sensible:

- **Actuators** follow their applied command with a first-order lag (time constant
  :attr:`MockConfig.actuator_time_constant_s`, exact discretisation per internal step).
- **Surface**: the height at ``(x, y)`` is the bilinear interpolation of the measured heights
  of the four corner actuators of the module under the point, plus the rest height. Because
  neighbouring modules share their boundary actuators the surface is continuous. On the
  fabric margin (outside the actuator grid, within :attr:`MockConfig.fabric_margin_m`) the
  fabric continues at the height of the nearest grid edge, flat in the outward direction.
- **Objects** are independent point masses (they do not collide with each other) that slide
  downhill: horizontal acceleration ``-g * grad(h)`` (small-slope approximation) minus
  ``drag * velocity``, integrated semi-implicitly. An object at rest (speed below
  :attr:`MockConfig.rest_speed_m_s`) on a slope below :attr:`MockConfig.static_slope` stays
  put (static friction), so a level surface keeps everything still. The object's centre is at
  surface height + ``spec.half_height_m``; its orientation is its start yaw.
- **Leaving**: an object that leaves the actuator grid emits ``object_outside_workspace``;
  one that leaves the fabric (workspace + margin) emits ``object_off_platform``, stops moving
  in xy and falls to the floor (``z = 0`` is the floor; the rest surface is at
  ``limits.rest_height_m``). Each event is emitted once per object until the next reset.
- **Tracking** goes through :class:`~mantagrid.platform.tracking.SimulatedTracker`: frames are
  taken at the tracker's rate (positions linearly interpolated inside an internal step), so
  tracked poses carry validity and frame timestamps like the simulation's.

The only randomness is the tracker's, seeded from :attr:`Scene.seed`: the same scene and the
same commands give identical observations.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from mantagrid.configuration import ConfigModel
from mantagrid.errors import PlatformError, SimulationError
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.platform.base import (
    DEFAULT_CONTROL_PERIOD_S,
    ActuatorLimits,
    FloatArray,
    Observation,
    Platform,
    Scene,
)
from mantagrid.platform.tracking import SimulatedTracker, TrackerConfig

_TIME_EPS = 1e-9


class MockConfig(ConfigModel):
    """Settings of :class:`MockPlatform`."""

    timestep_s: float = Field(0.01, gt=0.0, le=1.0, description="internal integration step")
    actuator_time_constant_s: float = Field(
        0.05, ge=0.0, le=10.0, description="first-order lag of measured height (0: instant)"
    )
    tracker: TrackerConfig = Field(default_factory=TrackerConfig)
    gravity_m_s2: float = Field(9.81, ge=0.0, le=100.0)
    drag_per_s: float = Field(
        1.0, ge=0.0, le=1000.0, description="sliding/rolling drag: deceleration per unit speed"
    )
    static_slope: float = Field(
        0.01, ge=0.0, le=10.0, description="objects at rest do not move on slopes below this"
    )
    rest_speed_m_s: float = Field(
        1e-3, ge=0.0, le=1.0, description="speed below which an object counts as at rest"
    )
    fabric_margin_m: float = Field(
        0.1, ge=0.0, le=10.0, description="fabric beyond the outermost actuators"
    )


def _yaw_quaternion(yaw_rad: float) -> FloatArray:
    return np.array([math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)])


class MockPlatform(Platform):
    """Point masses sliding on a bilinear surface; see the module documentation."""

    def __init__(
        self,
        layout: Layout,
        config: MockConfig | None = None,
        limits: ActuatorLimits | None = None,
        control_period_s: float = DEFAULT_CONTROL_PERIOD_S,
    ) -> None:
        super().__init__(layout, limits=limits, control_period_s=control_period_s)
        self.config = config or MockConfig()
        self._substeps = max(1, math.ceil(control_period_s / self.config.timestep_s - 1e-9))
        self._h = control_period_s / self._substeps
        tau = self.config.actuator_time_constant_s
        self._alpha = 1.0 - math.exp(-self._h / tau) if tau > 0 else 1.0
        n = self.n_actuators
        self._heights = np.zeros(n)
        self._applied = np.zeros(n)
        self._periods = 0
        self._names: tuple[str, ...] = ()
        self._half_heights = np.zeros(0)
        self._quats: dict[str, FloatArray] = {}
        self._pos = np.zeros((0, 3))
        self._vel = np.zeros((0, 2))
        self._vz = np.zeros(0)
        self._outside = np.zeros(0, dtype=bool)
        self._off = np.zeros(0, dtype=bool)
        self._tracker: SimulatedTracker | None = None

    # ------------------------------------------------------------------ public extras
    @property
    def time_s(self) -> float:
        """Platform clock: control periods applied since the last reset."""
        return self._periods * self.control_period_s

    def true_positions(self) -> dict[str, FloatArray]:
        """Ground-truth object centres (x, y, z), platform frame, metres."""
        if self._tracker is None:
            raise PlatformError("true_positions() before reset(): reset the platform first")
        return {name: self._pos[i].copy() for i, name in enumerate(self._names)}

    def surface_height(self, x: float, y: float) -> float:
        """Absolute surface height (rest height included) at (x, y) from measured heights."""
        heights, _ = self._surface(np.array([[x, y]], dtype=float))
        return float(heights[0])

    def surface_gradient(self, x: float, y: float) -> tuple[float, float]:
        """(dh/dx, dh/dy) of the surface at (x, y) (zero outward on the fabric margin)."""
        _, grad = self._surface(np.array([[x, y]], dtype=float))
        return (float(grad[0, 0]), float(grad[0, 1]))

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "mock": self.config.model_dump()}

    # ------------------------------------------------------------------ Platform hooks
    def _reset(self, scene: Scene) -> Observation:
        n = self.n_actuators
        self._heights = np.zeros(n)
        self._applied = np.zeros(n)
        self._periods = 0
        objs = scene.objects
        self._names = scene.names
        self._half_heights = np.array([o.spec.half_height_m for o in objs], dtype=float)
        self._quats = {o.name: _yaw_quaternion(o.yaw_rad) for o in objs}
        xy = np.array([[o.x, o.y] for o in objs], dtype=float).reshape(-1, 2)
        self._vel = np.zeros((len(objs), 2))
        self._vz = np.zeros(len(objs))
        self._outside = np.zeros(len(objs), dtype=bool)
        self._off = np.zeros(len(objs), dtype=bool)
        surface, _ = self._surface(xy)
        self._pos = np.column_stack([xy, surface + self._half_heights]).reshape(-1, 3)
        self._tracker = SimulatedTracker(self.config.tracker, self._names, scene.seed)
        self._capture_until(0.0, self._pos, self._pos, 0.0)
        return self._observation(())

    def _apply(self, applied: FloatArray) -> Observation:
        self._applied = applied.copy()
        events: list[Event] = []
        t_start = self.time_s
        t_end = (self._periods + 1) * self.control_period_s
        for k in range(self._substeps):
            t0 = t_start + k * self._h
            t1 = t_end if k == self._substeps - 1 else t_start + (k + 1) * self._h
            previous = self._pos.copy()
            self._step(t1 - t0)
            events.extend(self._detect_leaving(t1))
            if not np.all(np.isfinite(self._pos)) or not np.all(np.isfinite(self._heights)):
                raise SimulationError(f"mock state became non-finite at t={t1:.3f} s")
            self._capture_until(t1, previous, self._pos, t0)
        self._periods += 1
        return self._observation(tuple(events))

    # ------------------------------------------------------------------ model
    def _surface(self, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Absolute heights (k,) and gradients (k, 2) at points (k, 2)."""
        lay = self.layout
        pitch = lay.pitch_m
        u = (xy[:, 0] - lay.x_min) / pitch
        v = (lay.y_max - xy[:, 1]) / pitch
        uc = np.clip(u, 0.0, lay.cols)
        vc = np.clip(v, 0.0, lay.rows)
        col = np.clip(np.floor(uc), 0, lay.cols - 1).astype(int)
        row = np.clip(np.floor(vc), 0, lay.rows - 1).astype(int)
        fu = uc - col
        fv = vc - row
        grid = self._heights.reshape(lay.rows + 1, lay.cols + 1)
        tl = grid[row, col]
        tr = grid[row, col + 1]
        bl = grid[row + 1, col]
        br = grid[row + 1, col + 1]
        height = (1 - fu) * (1 - fv) * tl + fu * (1 - fv) * tr + (1 - fu) * fv * bl + fu * fv * br
        dh_du = (1 - fv) * (tr - tl) + fv * (br - bl)
        dh_dv = (1 - fu) * (bl - tl) + fu * (br - tr)
        on_u = (u >= 0.0) & (u <= lay.cols)
        on_v = (v >= 0.0) & (v <= lay.rows)
        grad = np.column_stack(
            [np.where(on_u, dh_du / pitch, 0.0), np.where(on_v, -dh_dv / pitch, 0.0)]
        ).reshape(-1, 2)
        return height + self.limits.rest_height_m, grad

    def _step(self, h: float) -> None:
        cfg = self.config
        self._heights = self._heights + (self._applied - self._heights) * self._alpha
        if not self._names:
            return
        on = ~self._off
        xy = self._pos[:, :2].copy()
        _, grad = self._surface(xy)
        speed = np.linalg.norm(self._vel, axis=1)
        slope = np.linalg.norm(grad, axis=1)
        stuck = (speed < cfg.rest_speed_m_s) & (slope < cfg.static_slope)
        moving = on & ~stuck
        vel = (self._vel - cfg.gravity_m_s2 * grad * h) / (1.0 + cfg.drag_per_s * h)
        self._vel = np.where(moving[:, None], vel, 0.0)
        xy = xy + self._vel * h
        surface, _ = self._surface(xy)
        z = surface + self._half_heights
        # off the fabric: no xy motion, free fall to the floor (z = 0)
        vz = self._vz - cfg.gravity_m_s2 * h
        falling_z = np.maximum(self._pos[:, 2] + vz * h, self._half_heights)
        self._vz = np.where(self._off, vz, 0.0)
        self._pos = np.column_stack([xy, np.where(self._off, falling_z, z)])

    def _detect_leaving(self, time_s: float) -> list[Event]:
        lay = self.layout
        margin = self.config.fabric_margin_m
        half_w, half_h = lay.width_m / 2, lay.height_m / 2
        events: list[Event] = []
        for i, name in enumerate(self._names):
            if self._off[i]:
                continue
            x, y = float(self._pos[i, 0]), float(self._pos[i, 1])
            position = [float(c) for c in self._pos[i]]
            if not self._outside[i] and not lay.contains(x, y):
                self._outside[i] = True
                events.append(
                    Event(
                        time_s=time_s,
                        kind="object_outside_workspace",
                        message=f"object {name!r} left the actuator grid at "
                        f"({x:.3f}, {y:.3f}) m and is on the fabric margin",
                        data={"object": name, "position": position},
                    )
                )
            if abs(x) > half_w + margin or abs(y) > half_h + margin:
                self._off[i] = True
                self._vel[i] = 0.0
                self._vz[i] = 0.0
                events.append(
                    Event(
                        time_s=time_s,
                        kind="object_off_platform",
                        message=f"object {name!r} fell off the platform at ({x:.3f}, {y:.3f}) m",
                        data={"object": name, "position": position},
                    )
                )
        return events

    # ------------------------------------------------------------------ tracking
    def _capture_until(self, t1: float, start: FloatArray, end: FloatArray, t0: float) -> None:
        """Take every tracker frame due by ``t1``, interpolating poses over [t0, t1]."""
        tracker = self._tracker
        if tracker is None:  # pragma: no cover - reset creates it
            raise PlatformError("tracker used before reset")
        while tracker.due(t1):
            frame_t = tracker.next_time_s()
            span = t1 - t0
            w = min(max((frame_t - t0) / span, 0.0), 1.0) if span > _TIME_EPS else 1.0
            pos = start + w * (end - start)
            positions = {name: pos[i] for i, name in enumerate(self._names)}
            tracker.capture(frame_t, positions, self._quats)

    def _observation(self, events: tuple[Event, ...]) -> Observation:
        tracker = self._tracker
        objects = tracker.latest() if tracker is not None else {}
        return Observation(
            time_s=self.time_s,
            objects={name: objects[name] for name in self._names},
            actuator_heights=self._heights.copy(),
            applied_commands=self._applied.copy(),
            events=events,
        )

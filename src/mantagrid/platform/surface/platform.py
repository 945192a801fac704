"""The reduced-order surface backend of the Platform contract.

The sheet is the analytic surface of :class:`mantagrid.surface.SurfaceShape`, computed from
the actuator heights; the objects are MuJoCo rigid bodies, each resting on its own contact
tile that follows the tangent plane of the surface under it every physics step (see
:mod:`mantagrid.platform.surface.builder`). The actuators follow their commands through the
same first-order lag as the fabric backend's. One :meth:`SurfacePlatform.apply` holds the
commands for one control period; the simulated tracker takes frames at its own rate.

Events, as the fabric backend reports them: ``object_outside_workspace`` (on the margin),
``object_off_platform`` (off the sheet or fallen), ``object_below_fabric`` (under the
surface), ``solver_warning``; non-finite state raises :class:`SimulationError`.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.platform.actuator_speed import SpeedLimitedReference
from mantagrid.platform.base import ActuatorLimits, FloatArray, Observation, Scene
from mantagrid.platform.mujoco_base import MujocoPlatform, yaw_quaternion
from mantagrid.platform.surface.builder import SurfaceModel, build_surface_model
from mantagrid.platform.surface.config import SurfaceConfig
from mantagrid.platform.surface.tiles import (
    PARKED_Z,
    TilePlanner,
    along_surface,
    tilt_quaternions,
)
from mantagrid.platform.tracking import SimulatedTracker
from mantagrid.surface.carry import cloth_velocity
from mantagrid.surface.params import SurfaceParams, default_params, load_params
from mantagrid.surface.polynomial import evaluate_patches, supports_polynomial
from mantagrid.surface.shape import BoolArray, SurfaceShape

FEW_OBJECTS = 6
"""Up to this many objects the surface is evaluated point by point in Python floats (when
tiles are placed every step)."""


class SurfacePlatform(MujocoPlatform):
    """A platform whose sheet is a computed surface: fast, for sweeps and large grids."""

    def __init__(
        self,
        layout: Layout,
        config: SurfaceConfig | None = None,
        params: SurfaceParams | None = None,
    ) -> None:
        self.config = config or SurfaceConfig()
        if params is None:
            params = (
                load_params(self.config.params_file)
                if self.config.params_file is not None
                else default_params()
            )
        self.params = params
        super().__init__(
            layout,
            ActuatorLimits(-self.config.stroke_m, self.config.stroke_m, self.config.rest_height_m),
            self.config.control_period_s,
            self.config.timestep_s,
            self.config.tracker,
        )
        tau = self.config.actuator_timeconst_s
        self._alpha = 1.0 if tau == 0.0 else 1.0 - math.exp(-self.config.timestep_s / tau)
        max_speed = self.config.actuator_max_speed_m_s
        self._ramp = (
            None
            if max_speed is None
            else SpeedLimitedReference(layout.n_actuators, max_speed, self.config.timestep_s)
        )
        self.shape = SurfaceShape(layout, params)
        self._built: SurfaceModel | None = None
        self._heights = np.zeros(layout.n_actuators)
        self._sags: tuple[FloatArray, FloatArray, FloatArray] | None = None
        self._sag_heights = np.zeros(layout.n_actuators)
        self._rates = np.zeros(layout.n_actuators)
        self._cloth: FloatArray | None = None
        """'step' tiles: the cloth's velocity under each object this step (None: no carry)."""
        self._in_contact = np.zeros(0, dtype=bool)
        self._half_heights = np.zeros(0)
        self._tile_offset = self.config.rest_height_m + self.params.contact_offset_m
        self._planner = (
            TilePlanner(
                self.shape,
                self.config.timestep_s,
                self._alpha,
                self._tile_offset,
                self.config.rise_lead_steps * self.config.timestep_s
                if self.config.carry_on_rising_surface
                else 0.0,
            )
            if self.config.tile_update == "period" and supports_polynomial(self.shape)
            else None
        )

    # ------------------------------------------------------------------ model access
    @property
    def built(self) -> SurfaceModel:
        if self._built is None:
            self._built = build_surface_model(self.layout, self.config, self.params, ())
        return self._built

    @property
    def tile_planner(self) -> TilePlanner | None:
        """The planner of whole periods' tiles (None when they are placed every step)."""
        return self._planner

    @property
    def sheet(self) -> str:
        """The fabric sheet the surface stands for: ``draped`` when its boundaries hang as
        catenaries (``slack_ratio`` set), else ``taut``; the control tuning follows it."""
        return "taut" if self.params.slack_ratio is None else "draped"

    @property
    def tuning_backend(self) -> str:
        """The name the surface's own control tuning is looked up by
        (``runtime.tuning.BACKEND_TUNINGS``, over the sheet's)."""
        return "surface"

    def describe(self) -> dict[str, Any]:
        info = super().describe()
        info["surface"] = self.config.model_dump(mode="json")
        info["surface_params"] = self.params.model_dump(mode="json")
        info["mujoco_version"] = mujoco.__version__
        return info

    # ------------------------------------------------------------------ contract
    def _reset(self, scene: Scene) -> Observation:
        specs = tuple(obj.spec for obj in scene.objects)
        if self._built is None or self._built.objects != specs:
            self._built = build_surface_model(self.layout, self.config, self.params, specs)
            self._data = None
            self._renderers.clear()
        built = self.built
        self._half_heights = np.array([spec.half_height_m for spec in built.objects])
        self._in_contact = np.zeros(built.model.ngeom, dtype=bool)
        if self._data is None:
            self._data = mujoco.MjData(built.model)
        data = self._data
        mujoco.mj_resetData(built.model, data)
        self._heights = np.zeros(self.n_actuators)
        self._applied = np.zeros(self.n_actuators)
        self._rates = np.zeros(self.n_actuators)
        if self._ramp is not None:
            self._ramp.reset(self._heights)
        self._cloth = None
        self._sags = None
        if self._planner is not None:
            self._planner.reset()
        for index, obj in enumerate(scene.objects):
            z, _ = self.shape.height(obj.x, obj.y, self._heights)
            adr = built.object_qpos[index]
            data.qpos[adr : adr + 3] = (
                obj.x,
                obj.y,
                float(z) + self._tile_offset + obj.spec.half_height_m + self.config.drop_height_m,
            )
            data.qpos[adr + 3 : adr + 7] = yaw_quaternion(obj.yaw_rad)
        mujoco.mj_forward(built.model, data)
        self._advance(int(round(self.config.object_settle_s / self.config.timestep_s)))
        return self._start_tracking(scene)

    # ------------------------------------------------------------------ queries
    def actuator_heights(self) -> FloatArray:
        return self._heights.copy()

    def _current_sags(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        if self._sags is None:
            self._sags = self.shape.sags(self._heights)
        return self._sags

    def surface_height(self, x: float, y: float) -> float:
        """Height of the sheet's mid-surface at (x, y) (absolute z, metres)."""
        z, _ = self.shape.height(x, y, self._heights)
        return float(z) + self.config.rest_height_m

    # ------------------------------------------------------------------ stepping
    def _advance_period(self, steps: int, tracker: SimulatedTracker) -> None:
        if self._planner is None:
            super()._advance_period(steps, tracker)
            return
        self._advance_planned(steps, tracker)

    def _advance(self, n: int) -> None:
        if self._planner is not None:
            done = 0
            while done < n:  # in blocks of at most one control period
                block = min(self._substeps, n - done)
                self._advance_planned(block, None)
                done += block
            return
        self._advance_every_step(n)

    def _advance_planned(self, steps: int, tracker: SimulatedTracker | None) -> None:
        """``steps`` physics steps with the tiles planned for all of them at once
        (:mod:`mantagrid.platform.surface.tiles`); the tracker, if given, takes its frames
        on the way, as :meth:`MujocoPlatform._advance_period` would."""
        assert self._planner is not None
        model = self.model
        data = self.data
        n = len(self.built.objects)
        plan = self._planner.plan(
            self._heights,
            self._applied,
            steps,
            data.qpos[: 7 * n].reshape(n, 7)[:, :3],
            data.qvel[: 6 * n].reshape(n, 6)[:, :3],
            data.qacc[: 6 * n].reshape(n, 6)[:, :3],
            None if self._ramp is None else self._ramp.path(self._applied, steps),
        )
        capture = self._frames_to_capture(steps, tracker)
        tiles = n > 0  # no objects: no tiles to place
        mocap_pos, mocap_quat = data.mocap_pos, data.mocap_quat
        cloth = None if plan.cloth is None else plan.cloth * self._touching()[None, :, None]
        position = data.qpos[: 7 * n].reshape(n, 7)[:, :3]
        linear = data.qvel[: 6 * n].reshape(n, 6)[:, :3]
        dt = self._timestep_s
        for j in range(steps):
            if tiles:
                mocap_pos[:] = plan.positions[j]
                mocap_quat[:] = plan.quaternions[j]
            if cloth is None:
                mujoco.mj_step(model, data)
            else:  # the step in the frame of the cloth under each object
                linear -= cloth[j]
                mujoco.mj_step(model, data)
                linear += cloth[j]
                position += cloth[j] * dt
            if capture[j]:
                self._capture()
        self._heights = plan.end_heights
        self._rates = plan.end_rates

    def _frames_to_capture(self, steps: int, tracker: SimulatedTracker | None) -> list[bool]:
        """After which of the next ``steps`` steps the tracker takes a frame (at most one a
        step, as the step-by-step loop takes them). When only the last frame matters
        (no noise, no dropouts) the earlier ones are counted as skipped."""
        capture = [False] * steps
        if tracker is None:
            return capture
        t0 = float(self.data.time)
        dt = self._timestep_s
        due: list[int] = []
        for j in range(steps):
            if t0 + (j + 1) * dt + 1e-9 >= (tracker.next_frame_index + len(due)) * tracker.period_s:
                due.append(j)
        if not due:
            return capture
        if tracker.uses_every_frame:
            for j in due:
                capture[j] = True
        else:
            tracker.skip(len(due) - 1)
            capture[due[-1]] = True
        return capture

    def _advance_every_step(self, n: int) -> None:
        """``n`` physics steps, the tiles placed under the objects' actual positions before
        every one (the reference that the planned periods are tested against)."""
        model = self.model
        data = self.data
        built = self.built
        alpha = self._alpha
        refresh = self.config.sag_refresh_m
        per_second = 1.0 / self.config.timestep_s
        ramp = self._ramp
        for _ in range(n):
            target = self._applied if ramp is None else ramp.advance(self._applied)
            step = alpha * (target - self._heights)
            self._heights += step
            self._rates = step * per_second
            if self._sags is None or np.max(np.abs(self._heights - self._sag_heights)) > refresh:
                self._sags = self.shape.sags(self._heights)
                self._sag_heights = self._heights.copy()
            if built.objects:
                self._place_tiles(built, data, self._sags)
            cloth = self._cloth
            if cloth is None:
                mujoco.mj_step(model, data)
            else:  # the step in the frame of the cloth under each object
                n = len(built.objects)
                linear = data.qvel[: 6 * n].reshape(n, 6)[:, :3]
                linear -= cloth
                mujoco.mj_step(model, data)
                linear += cloth
                data.qpos[: 7 * n].reshape(n, 7)[:, :3] += cloth * self._timestep_s

    def _place_tiles(
        self,
        built: SurfaceModel,
        data: mujoco.MjData,
        sags: tuple[FloatArray, FloatArray, FloatArray],
    ) -> None:
        # the model holds only the objects' free joints and their tiles (the only mocap
        # bodies), in scene order: plain views of qpos, qvel and mocap stand for gathers
        n = len(built.objects)
        pose = data.qpos[: 7 * n].reshape(n, 7)
        x = pose[:, 0]
        y = pose[:, 1]
        planes = (
            self.shape.contact_planes_few if x.size <= FEW_OBJECTS else self.shape.contact_planes
        )
        z, gx, gy, on_sheet, rise = planes(x, y, self._heights, sags, self._rates)
        inv_norm = 1.0 / np.sqrt(1.0 + gx * gx + gy * gy)
        mocap_pos = data.mocap_pos
        mocap_pos[:, 0] = x
        mocap_pos[:, 1] = y
        mocap_pos[:, 2] = np.where(on_sheet, z + self._tile_offset, PARKED_Z)
        data.mocap_quat[:] = tilt_quaternions(gx, gy, inv_norm)
        if self.params.cloth_carry_gain > 0.0:
            params = self.params
            horizontal = cloth_velocity(
                self.layout, params.cloth_carry_gain, params.cloth_carry_length_m, x, y, self._rates
            )
            horizontal *= (on_sheet & self._touching())[:, None]
            self._cloth = along_surface(gx, gy, horizontal)
        if self.config.carry_on_rising_surface and rise.max() > 0.0:
            self._carry(built, data, rise, gx, gy, inv_norm, on_sheet)

    def _touching(self) -> BoolArray:
        """Which objects touch their tile now (only those does the cloth carry)."""
        in_contact = self._in_contact
        in_contact[:] = False
        data = self.data
        in_contact[data.contact.geom[: data.ncon].reshape(-1)] = True
        touching: BoolArray = in_contact[self.built.tile_geom]
        return touching

    def _carry(
        self,
        built: SurfaceModel,
        data: mujoco.MjData,
        rise: FloatArray,
        gx: FloatArray,
        gy: FloatArray,
        inv_norm: FloatArray,
        on_sheet: BoolArray,
    ) -> None:
        """A tile is a mocap body: MuJoCo sees it move but not its velocity, so a rising
        surface would only push an object by penetrating it. An object touching its tile is
        given at least the surface's velocity along the normal (a velocity projection, as
        position-based dynamics does); its tangential motion is left alone. A falling
        surface simply lets the object follow under gravity or separate."""
        in_contact = self._in_contact
        in_contact[:] = False
        in_contact[data.contact.geom[: data.ncon].reshape(-1)] = True
        selected = np.flatnonzero((rise > 0.0) & in_contact[built.tile_geom] & on_sheet)
        if selected.size == 0:
            return
        scale = inv_norm[selected]
        normal = np.stack([-gx[selected] * scale, -gy[selected] * scale, scale], axis=1)
        n = len(built.objects)
        velocity = data.qvel[: 6 * n].reshape(n, 6)
        linear = velocity[selected, :3]
        deficit = rise[selected] * scale - np.einsum("ij,ij->i", linear, normal)
        push = deficit > 0.0
        if push.any():
            velocity[selected[push], :3] = linear[push] + deficit[push, None] * normal[push]

    def _scan_objects(self, scene: Scene, events: list[Event], time_s: float) -> None:
        built = self.built
        if not built.objects:
            return
        rest = self.config.rest_height_m
        positions = self.data.xpos[built.object_body]
        x, y, z = positions[:, 0], positions[:, 1], positions[:, 2]
        if self._planner is not None:
            coeffs = self._planner.coefficients(self._heights)
            surface, _, _, on_sheet = evaluate_patches(self.shape, coeffs, x, y)
        else:
            surface, _, _, on_sheet = self.shape.height_and_gradient(
                x, y, self._heights, self._current_sags()
            )
        off = ~on_sheet | (z < rest - self.config.lost_below_rest_m)
        half_w, half_h = 0.5 * self.layout.width_m, 0.5 * self.layout.height_m
        outside = ~off & ((np.abs(x) > half_w) | (np.abs(y) > half_h))
        below = ~off & (z < surface + rest - 0.5 * self._half_heights)
        for flagged, kind in (
            (off, "object_off_platform"),
            (outside, "object_outside_workspace"),
            (below, "object_below_fabric"),
        ):
            for index in np.flatnonzero(flagged):
                self._report(events, built.objects[index].name, kind, time_s, positions[index])

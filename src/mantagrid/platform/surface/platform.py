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
from mantagrid.platform.base import ActuatorLimits, FloatArray, Observation, Scene
from mantagrid.platform.mujoco_base import MujocoPlatform, yaw_quaternion
from mantagrid.platform.surface.builder import SurfaceModel, build_surface_model
from mantagrid.platform.surface.config import SurfaceConfig
from mantagrid.surface.params import SurfaceParams, default_params, load_params
from mantagrid.surface.shape import BoolArray, SurfaceShape

_PARKED_Z = -10.0
FEW_OBJECTS = 6
"""Up to this many objects the surface is evaluated point by point in Python floats."""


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
        self.shape = SurfaceShape(layout, params)
        self._built: SurfaceModel | None = None
        self._heights = np.zeros(layout.n_actuators)
        self._sags: tuple[FloatArray, FloatArray, FloatArray] | None = None
        self._sag_heights = np.zeros(layout.n_actuators)
        self._rates = np.zeros(layout.n_actuators)
        self._in_contact = np.zeros(0, dtype=bool)
        self._tile_offset = self.config.rest_height_m + self.params.contact_offset_m

    # ------------------------------------------------------------------ model access
    @property
    def built(self) -> SurfaceModel:
        if self._built is None:
            self._built = build_surface_model(self.layout, self.config, self.params, ())
        return self._built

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
        self._in_contact = np.zeros(built.model.ngeom, dtype=bool)
        if self._data is None:
            self._data = mujoco.MjData(built.model)
        data = self._data
        mujoco.mj_resetData(built.model, data)
        self._heights = np.zeros(self.n_actuators)
        self._applied = np.zeros(self.n_actuators)
        self._rates = np.zeros(self.n_actuators)
        self._sags = None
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

    def surface_height(self, x: float, y: float) -> float:
        """Height of the sheet's mid-surface at (x, y) (absolute z, metres)."""
        z, _ = self.shape.height(x, y, self._heights)
        return float(z) + self.config.rest_height_m

    # ------------------------------------------------------------------ stepping
    def _advance(self, n: int) -> None:
        """``n`` physics steps: actuators follow their commands, tiles follow the surface."""
        model = self.model
        data = self.data
        built = self.built
        alpha = self._alpha
        refresh = self.config.sag_refresh_m
        per_second = 1.0 / self.config.timestep_s
        for _ in range(n):
            step = alpha * (self._applied - self._heights)
            self._heights += step
            self._rates = step * per_second
            if self._sags is None or np.max(np.abs(self._heights - self._sag_heights)) > refresh:
                self._sags = self.shape.sags(self._heights)
                self._sag_heights = self._heights.copy()
            if built.objects:
                self._place_tiles(built, data, self._sags)
            mujoco.mj_step(model, data)

    def _place_tiles(
        self,
        built: SurfaceModel,
        data: mujoco.MjData,
        sags: tuple[FloatArray, FloatArray, FloatArray],
    ) -> None:
        # the model holds only the objects' free joints and their tiles (the only mocap
        # bodies), in scene order: plain views of qpos, qvel and mocap stand for gathers
        pose = data.qpos.reshape(-1, 7)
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
        mocap_pos[:, 2] = np.where(on_sheet, z + self._tile_offset, _PARKED_Z)
        data.mocap_quat[:] = tilt_quaternions(gx, gy, inv_norm)
        if self.config.carry_on_rising_surface and rise.max() > 0.0:
            self._carry(built, data, rise, gx, gy, inv_norm, on_sheet)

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
        velocity = data.qvel.reshape(-1, 6)
        linear = velocity[selected, :3]
        deficit = rise[selected] * scale - np.einsum("ij,ij->i", linear, normal)
        push = deficit > 0.0
        if push.any():
            velocity[selected[push], :3] = linear[push] + deficit[push, None] * normal[push]

    def _scan_objects(self, scene: Scene, events: list[Event], time_s: float) -> None:
        floor_z = self.config.rest_height_m - self.config.lost_below_rest_m
        rest = self.config.rest_height_m
        positions = self.data.xpos[self.built.object_body]
        if self._sags is None:
            self._sags = self.shape.sags(self._heights)
        surface, _, _, on_sheet = self.shape.height_and_gradient(
            positions[:, 0], positions[:, 1], self._heights, self._sags
        )
        for index, (spec, pos) in enumerate(zip(self.built.objects, positions, strict=True)):
            x, y, z = (float(v) for v in pos)
            if not bool(on_sheet[index]) or z < floor_z:
                self._report(events, spec.name, "object_off_platform", time_s, pos)
                continue
            if not self.layout.contains(x, y):
                self._report(events, spec.name, "object_outside_workspace", time_s, pos)
            if z < float(surface[index]) + rest - 0.5 * spec.half_height_m:
                self._report(events, spec.name, "object_below_fabric", time_s, pos)

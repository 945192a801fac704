"""The MuJoCo fabric backend of the Platform contract.

One :meth:`FabricPlatform.apply` holds the commands for one control period (default 0.1 s),
stepping the physics at 1 kHz inside and letting the simulated tracker take frames at its
own rate (default 120 Hz). The backend reports what it detects, and hides nothing:

- non-finite state raises :class:`~mantagrid.errors.SimulationError` (the run cannot go on);
- an object that leaves the actuator grid but is still on the fabric margin gives an
  ``object_outside_workspace`` event; one that leaves the sheet or falls gives
  ``object_off_platform``; one whose centre is under the fabric gives
  ``object_below_fabric`` (tunnelling). Each is reported once per object per reset;
- MuJoCo warnings (for instance an under-converged solver) give ``solver_warning`` events.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.platform.actuator_speed import SpeedLimitedReference
from mantagrid.platform.base import ActuatorLimits, FloatArray, Observation, Scene
from mantagrid.platform.fabric.builder import BuiltModel, build_model
from mantagrid.platform.fabric.config import FabricPlatformConfig
from mantagrid.platform.fabric.sheet import sheet_summary
from mantagrid.platform.mujoco_base import MujocoPlatform, yaw_quaternion


class FabricPlatform(MujocoPlatform):
    """A platform simulated in MuJoCo, fabric and all."""

    def __init__(self, layout: Layout, config: FabricPlatformConfig | None = None) -> None:
        self.config = config or FabricPlatformConfig()
        super().__init__(
            layout,
            ActuatorLimits(-self.config.stroke_m, self.config.stroke_m, self.config.rest_height_m),
            self.config.control_period_s,
            self.config.timestep_s,
            self.config.tracker,
        )
        self._built: BuiltModel | None = None
        max_speed = self.config.actuator.max_speed_m_s
        self._ramp = (
            None
            if max_speed is None
            else SpeedLimitedReference(layout.n_actuators, max_speed, self.config.timestep_s)
        )
        self._settled_fabric: tuple[FloatArray, FloatArray, FloatArray] | None = None

    # ------------------------------------------------------------------ model access
    @property
    def built(self) -> BuiltModel:
        if self._built is None:
            self._built = build_model(self.layout, self.config, ())
        return self._built

    @property
    def sheet(self) -> str:
        """The sheet's kind (``taut``, ``draped``): which control tuning it wants."""
        return str(self.config.fabric.kind)

    def describe(self) -> dict[str, Any]:
        info = super().describe()
        info["fabric"] = self.config.model_dump()
        info["sheet"] = sheet_summary(self.built.sheet)
        info["model_sizes"] = self.built.sizes
        info["mujoco_version"] = mujoco.__version__
        return info

    # ------------------------------------------------------------------ contract
    def _reset(self, scene: Scene) -> Observation:
        specs = tuple(obj.spec for obj in scene.objects)
        if self._built is None or self._built.objects != specs:
            self._built = build_model(self.layout, self.config, specs)
            self._data = None
            self._settled_fabric = None
            self._renderers.clear()
        built = self._built
        if self._data is None:
            self._data = mujoco.MjData(built.model)
        data = self._data
        self._applied = np.zeros(self.n_actuators)
        if self._ramp is not None:
            self._ramp.reset(self._applied)
        self._settle_fabric()
        # place the objects on the sagging sheet, then let them seat
        for index, obj in enumerate(scene.objects):
            z = built.sheet.rest_height_under(
                data.flexvert_xpos, obj.x, obj.y, obj.spec.footprint_radius_m
            )
            z += obj.spec.half_height_m + self.config.drop_height_m + self.config.fabric.radius_m
            adr = built.object_qpos[index]
            data.qpos[adr : adr + 3] = (obj.x, obj.y, z)
            data.qpos[adr + 3 : adr + 7] = yaw_quaternion(obj.yaw_rad)
            dof = built.object_dof[index]
            data.qvel[dof : dof + 6] = 0.0
        mujoco.mj_forward(built.model, data)
        self._applied = np.zeros(self.n_actuators)
        data.ctrl[built.actuator_ctrl] = 0.0
        self._advance(int(round(self.config.object_settle_s / self.config.timestep_s)))
        return self._start_tracking(scene)

    def _hold_commands(self, applied: FloatArray) -> None:
        if self._ramp is None:  # else each step's reference, in _advance
            self.data.ctrl[self.built.actuator_ctrl] = applied

    # ------------------------------------------------------------------ queries
    def actuator_heights(self) -> FloatArray:
        """Measured heights relative to rest (joint positions)."""
        return np.array(self.data.qpos[self.built.actuator_qpos], dtype=float)

    def fabric_vertices(self) -> FloatArray:
        """Current fabric vertex positions, (n_vertices, 3), material-grid row-major order."""
        return np.array(self.data.flexvert_xpos, dtype=float)

    def surface_height(self, x: float, y: float) -> float:
        """Height (world z) of the fabric's mid-surface at (x, y); NaN off the sheet."""
        return self.built.sheet.height_at(self.data.flexvert_xpos, x, y)

    # ------------------------------------------------------------------ internals
    def _advance(self, n: int) -> None:
        if n <= 0:
            return
        if self._ramp is None:
            mujoco.mj_step(self.model, self.data, nstep=n)
            return
        model, data, ramp = self.model, self.data, self._ramp
        ctrl = self.built.actuator_ctrl
        for _ in range(n):  # the speed-limited reference, step by step
            data.ctrl[ctrl] = ramp.advance(self._applied)
            mujoco.mj_step(model, data)

    def _settle_fabric(self) -> None:
        """Let the sheet sag into shape alone (cached per model) and restore that state."""
        built = self.built
        data = self.data
        if self._settled_fabric is None:
            mujoco.mj_resetData(built.model, data)
            self._forget_warnings()
            chunk = 100
            steps = int(round(self.config.fabric_settle_s / self.config.timestep_s))
            for _ in range(max(1, steps // chunk)):
                self._park_objects()
                self._advance(chunk)
            self._park_objects()
            self._check_finite()
            self._settled_fabric = (data.qpos.copy(), data.qvel.copy(), data.act.copy())
        qpos, qvel, act = self._settled_fabric
        mujoco.mj_resetData(built.model, data)
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        data.act[:] = act
        mujoco.mj_forward(built.model, data)

    def _park_objects(self) -> None:
        built = self.built
        data = self.data
        for index in range(len(built.objects)):
            adr = built.object_qpos[index]
            data.qpos[adr : adr + 7] = (100.0 + 5 * index, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0)
            dof = built.object_dof[index]
            data.qvel[dof : dof + 6] = 0.0

    def _scan_objects(self, scene: Scene, events: list[Event], time_s: float) -> None:
        """Detect objects that left the workspace or the sheet, or went under it."""
        x0, x1, y0, y1 = self.built.sheet.extent
        floor_z = self.config.rest_height_m - self.config.lost_depth_m
        for spec, body in zip(self.built.objects, self.built.object_body, strict=True):
            name, pos = spec.name, self.data.xpos[body]
            x, y, z = (float(v) for v in pos)
            on_sheet = x0 <= x <= x1 and y0 <= y <= y1
            if not on_sheet or z < floor_z:
                self._report(events, name, "object_off_platform", time_s, pos)
                continue
            if not self.layout.contains(x, y):
                self._report(events, name, "object_outside_workspace", time_s, pos)
            surface = self.surface_height(x, y)
            if np.isfinite(surface) and z < surface - 0.5 * spec.half_height_m:
                self._report(events, name, "object_below_fabric", time_s, pos)

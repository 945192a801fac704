"""The MuJoCo fabric backend of the Platform contract.

One :meth:`SimPlatform.apply` holds the commands for one control period (default 0.1 s),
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

import math
from typing import Any

import mujoco
import numpy as np

from mantagrid.errors import SimulationError
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import (
    ActuatorLimits,
    FloatArray,
    Observation,
    Platform,
    PlatformEvent,
    Scene,
)
from mantagrid.platform.sim.builder import BuiltModel, build_model
from mantagrid.platform.sim.config import SimConfig
from mantagrid.platform.tracking import SimulatedTracker

_DIVERGENCE_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")
_WARNING_INDEX = {name: int(value) for name, value in mujoco.mjtWarning.__members__.items()}
_WARNING_NAMES = {
    int(value): name
    for name, value in mujoco.mjtWarning.__members__.items()
    if name != "mjNWARNING"
}


def _yaw_quat(yaw: float) -> FloatArray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


class SimPlatform(Platform):
    """A platform simulated in MuJoCo, fabric and all."""

    def __init__(self, layout: Layout, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        super().__init__(
            layout,
            ActuatorLimits(-self.config.stroke_m, self.config.stroke_m, self.config.rest_height_m),
            self.config.control_period_s,
        )
        steps = self.config.control_period_s / self.config.timestep_s
        if abs(steps - round(steps)) > 1e-6:
            raise SimulationError(
                f"control period {self.config.control_period_s} s is not a whole number of "
                f"physics steps of {self.config.timestep_s} s"
            )
        self._substeps = int(round(steps))
        self._built: BuiltModel | None = None
        self._data: mujoco.MjData | None = None
        self._settled_fabric: tuple[FloatArray, FloatArray, FloatArray] | None = None
        self._tracker: SimulatedTracker | None = None
        self._applied = np.zeros(layout.n_actuators)
        self._reported: set[tuple[str, str]] = set()
        self._warning_counts = np.zeros(len(_WARNING_NAMES), dtype=int)
        self._renderers: dict[tuple[int, int], Any] = {}

    # ------------------------------------------------------------------ model access
    @property
    def built(self) -> BuiltModel:
        if self._built is None:
            self._built = build_model(self.layout, self.config, ())
        return self._built

    @property
    def model(self) -> mujoco.MjModel:
        return self.built.model

    @property
    def data(self) -> mujoco.MjData:
        if self._data is None:
            raise SimulationError("no simulation state yet: call reset() first")
        return self._data

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def describe(self) -> dict[str, Any]:
        info = super().describe()
        info["sim"] = self.config.model_dump()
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
        self._settle_fabric()
        # place the objects on the sagging sheet, then let them seat
        for index, obj in enumerate(scene.objects):
            z = self.surface_height(obj.x, obj.y)
            z += obj.spec.half_height_m + self.config.drop_height_m + self.config.fabric.radius_m
            adr = built.object_qpos[index]
            data.qpos[adr : adr + 3] = (obj.x, obj.y, z)
            data.qpos[adr + 3 : adr + 7] = _yaw_quat(obj.yaw_rad)
            dof = built.object_dof[index]
            data.qvel[dof : dof + 6] = 0.0
        mujoco.mj_forward(built.model, data)
        self._applied = np.zeros(self.n_actuators)
        data.ctrl[built.actuator_ctrl] = 0.0
        self._step(int(round(self.config.object_settle_s / self.config.timestep_s)))
        data.time = 0.0
        self._reported = set()
        self._warning_counts = np.array([w.number for w in data.warning], dtype=int)
        self._tracker = SimulatedTracker(self.config.tracker, scene.names, scene.seed)
        self._capture()
        return self._observe(self._scan(scene))

    def _apply(self, applied: FloatArray) -> Observation:
        built = self.built
        data = self.data
        tracker = self._tracker
        assert tracker is not None and self._scene is not None
        self._applied = applied.copy()
        data.ctrl[built.actuator_ctrl] = applied
        timestep = self.config.timestep_s
        remaining = self._substeps
        while remaining > 0:
            until_frame = math.ceil((tracker.next_time_s() - data.time) / timestep - 1e-6)
            chunk = max(1, min(remaining, until_frame))
            self._step(chunk)
            remaining -= chunk
            if tracker.due(float(data.time)):
                self._capture()
        self._check_finite()
        return self._observe(self._scan(self._scene))

    def _close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        self._data = None

    # ------------------------------------------------------------------ queries
    def actuator_heights(self) -> FloatArray:
        """Measured heights relative to rest (joint positions)."""
        return np.array(self.data.qpos[self.built.actuator_qpos], dtype=float)

    def true_positions(self) -> dict[str, FloatArray]:
        """Ground-truth object positions (platform frame)."""
        built = self.built
        return {
            obj.name: np.array(self.data.xpos[body], dtype=float)
            for obj, body in zip(built.objects, built.object_body, strict=True)
        }

    def true_quaternions(self) -> dict[str, FloatArray]:
        built = self.built
        return {
            obj.name: np.array(self.data.xquat[body], dtype=float)
            for obj, body in zip(built.objects, built.object_body, strict=True)
        }

    def fabric_vertices(self) -> FloatArray:
        """Current fabric vertex positions, (n_vertices, 3), rest-grid row-major order."""
        return np.array(self.data.flexvert_xpos, dtype=float)

    def surface_height(self, x: float, y: float) -> float:
        """Height of the fabric's mid-surface at (x, y): bilinear over the rest-grid cell."""
        grid = self.built.grid
        z = self.data.flexvert_xpos[:, 2].reshape(grid.shape)
        ix = int(np.clip(np.searchsorted(grid.xs, x) - 1, 0, len(grid.xs) - 2))
        iy = int(np.clip(np.searchsorted(grid.ys, y) - 1, 0, len(grid.ys) - 2))
        tx = float(np.clip((x - grid.xs[ix]) / (grid.xs[ix + 1] - grid.xs[ix]), 0.0, 1.0))
        ty = float(np.clip((y - grid.ys[iy]) / (grid.ys[iy + 1] - grid.ys[iy]), 0.0, 1.0))
        return float(
            (1 - tx) * (1 - ty) * z[iy, ix]
            + tx * (1 - ty) * z[iy, ix + 1]
            + (1 - tx) * ty * z[iy + 1, ix]
            + tx * ty * z[iy + 1, ix + 1]
        )

    def render(self, width: int = 640, height: int = 480, camera: str = "overview") -> np.ndarray:
        """An RGB frame (height, width, 3) of the current state (needs an OpenGL context,
        for instance ``MUJOCO_GL=egl``)."""
        key = (width, height)
        if key not in self._renderers:
            self._renderers[key] = mujoco.Renderer(self.model, height=height, width=width)
        renderer = self._renderers[key]
        renderer.update_scene(self.data, camera=camera)
        return np.asarray(renderer.render())

    # ------------------------------------------------------------------ internals
    def _step(self, n: int) -> None:
        if n > 0:
            mujoco.mj_step(self.model, self.data, nstep=n)

    def _settle_fabric(self) -> None:
        """Let the sheet sag into shape alone (cached per model) and restore that state."""
        built = self.built
        data = self.data
        if self._settled_fabric is None:
            mujoco.mj_resetData(built.model, data)
            self._warning_counts = np.zeros(len(_WARNING_NAMES), dtype=int)
            chunk = 100
            steps = int(round(self.config.fabric_settle_s / self.config.timestep_s))
            for _ in range(max(1, steps // chunk)):
                self._park_objects()
                self._step(chunk)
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

    def _check_finite(self) -> None:
        """Raise if the state is non-finite, or MuJoCo met a bad value and reset it itself
        (it does that silently on NaN/huge qpos, qvel or qacc)."""
        data = self.data
        counts = self._warning_counts
        bad = [
            name
            for name in _DIVERGENCE_WARNINGS
            if data.warning[(i := _WARNING_INDEX[name])].number > counts[i]
        ]
        if bad or not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            detail = f" (MuJoCo reported {', '.join(bad)} and reset the state)" if bad else ""
            raise SimulationError(
                f"the simulation diverged at t={data.time:.3f} s: non-finite or exploding "
                f"positions, velocities or accelerations{detail}; try a smaller timestep or "
                "stiffer contact settings"
            )

    def _capture(self) -> None:
        assert self._tracker is not None
        self._tracker.capture(float(self.data.time), self.true_positions(), self.true_quaternions())

    def _scan(self, scene: Scene) -> tuple[PlatformEvent, ...]:
        """Detect objects that left the workspace or the sheet, or went under it."""
        events: list[PlatformEvent] = []
        time_s = float(self.data.time)
        x0, x1, y0, y1 = self.built.grid.extent
        floor_z = self.config.rest_height_m - self.config.lost_below_rest_m
        for name, pos in self.true_positions().items():
            x, y, z = (float(v) for v in pos)
            on_sheet = x0 <= x <= x1 and y0 <= y <= y1
            if not on_sheet or z < floor_z:
                self._report(events, name, "object_off_platform", time_s, pos)
                continue
            if not self.layout.contains(x, y):
                self._report(events, name, "object_outside_workspace", time_s, pos)
            spec = self._spec(name)
            surface = self.surface_height(x, y)
            if z < surface - 0.5 * spec.half_height_m:
                self._report(events, name, "object_below_fabric", time_s, pos)
        counts = np.array([w.number for w in self.data.warning], dtype=int)
        for index in np.flatnonzero(counts > self._warning_counts):
            warning = _WARNING_NAMES.get(int(index), str(index))
            events.append(
                PlatformEvent(
                    time_s,
                    "solver_warning",
                    f"MuJoCo warning {warning} ({counts[index] - self._warning_counts[index]} new)",
                    {"warning": warning, "count": int(counts[index])},
                )
            )
        self._warning_counts = counts
        return tuple(events)

    def _spec(self, name: str) -> ObjectSpec:
        for spec in self.built.objects:
            if spec.name == name:
                return spec
        raise SimulationError(f"no object {name!r} in the model")

    def _report(
        self, events: list[PlatformEvent], name: str, kind: str, time_s: float, pos: FloatArray
    ) -> None:
        if (name, kind) in self._reported:
            return
        self._reported.add((name, kind))
        text = {
            "object_off_platform": "left the platform",
            "object_outside_workspace": "left the workspace (on the fabric margin)",
            "object_below_fabric": "went through the fabric",
        }[kind]
        events.append(
            PlatformEvent(
                time_s,
                kind,
                f"object {name!r} {text} at ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f}) m",
                {"object": name, "position": [float(v) for v in pos]},
            )
        )

    def _observe(self, events: tuple[PlatformEvent, ...]) -> Observation:
        assert self._tracker is not None
        return Observation(
            time_s=float(self.data.time),
            objects=self._tracker.latest(),
            actuator_heights=self.actuator_heights(),
            applied_commands=self._applied.copy(),
            events=events,
        )

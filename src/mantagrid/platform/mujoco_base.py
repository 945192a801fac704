"""What the two MuJoCo backends (the fabric and the surface) share.

Both step a MuJoCo model whose objects are free bodies, hold each command for one control
period in physics steps, let the simulated tracker take frames at its own rate, report each
object event once per reset, turn MuJoCo's warnings into ``solver_warning`` events and
raise :class:`~mantagrid.errors.SimulationError` on divergence. :class:`MujocoPlatform`
does that; a backend builds its model, resets it and advances it.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from typing import Any, Protocol

import mujoco
import numpy as np

from mantagrid.errors import SimulationError
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import (
    ActuatorLimits,
    FloatArray,
    Observation,
    Platform,
    Scene,
)
from mantagrid.platform.mujoco_warnings import route_mujoco_warnings
from mantagrid.platform.tracking import SimulatedTracker, TrackerConfig

_DIVERGENCE_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")
_WARNING_INDEX = {name: int(value) for name, value in mujoco.mjtWarning.__members__.items()}
_WARNING_NAMES = {
    int(value): name
    for name, value in mujoco.mjtWarning.__members__.items()
    if name != "mjNWARNING"
}
_EVENT_TEXT = {
    "object_off_platform": "left the platform",
    "object_outside_workspace": "left the workspace (on the fabric margin)",
    "object_below_fabric": "went through the fabric",
}


def yaw_quaternion(yaw: float) -> FloatArray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


class BuiltObjects(Protocol):
    """What the shared code needs of a backend's compiled model."""

    @property
    def model(self) -> mujoco.MjModel: ...

    @property
    def objects(self) -> tuple[ObjectSpec, ...]: ...

    @property
    def object_body(self) -> np.ndarray: ...


class MujocoPlatform(Platform):
    """A Platform stepped in MuJoCo, with objects as free bodies and a simulated tracker."""

    def __init__(
        self,
        layout: Layout,
        limits: ActuatorLimits,
        control_period_s: float,
        timestep_s: float,
        tracker: TrackerConfig,
    ) -> None:
        super().__init__(layout, limits, control_period_s)
        route_mujoco_warnings()  # MuJoCo's warnings to logging, once per kind
        steps = control_period_s / timestep_s
        if abs(steps - round(steps)) > 1e-6:
            raise SimulationError(
                f"control period {control_period_s} s is not a whole number of "
                f"physics steps of {timestep_s} s"
            )
        self._substeps = int(round(steps))
        self._timestep_s = timestep_s
        self._tracker_config = tracker
        self._data: mujoco.MjData | None = None
        self._tracker: SimulatedTracker | None = None
        self._applied = np.zeros(layout.n_actuators)
        self._reported: set[tuple[str, str]] = set()
        self._warning_counts = np.zeros(len(_WARNING_NAMES), dtype=int)
        self._renderers: dict[tuple[int, int], Any] = {}
        self._warning_source: mujoco.MjData | None = None
        self._warning_views: list[Any] = []

    # ------------------------------------------------------------------ for subclasses
    @property
    @abstractmethod
    def built(self) -> BuiltObjects:
        """The compiled model and its object indices."""

    @abstractmethod
    def _advance(self, n: int) -> None:
        """``n`` physics steps with the commands in ``self._applied``."""

    @abstractmethod
    def _scan_objects(self, scene: Scene, events: list[Event], time_s: float) -> None:
        """Append the object events of this period (through :meth:`_report`)."""

    @abstractmethod
    def actuator_heights(self) -> FloatArray:
        """Measured heights relative to rest."""

    def _hold_commands(self, applied: FloatArray) -> None:
        """Hand the commands to the model (for instance its actuators' controls)."""

    # ------------------------------------------------------------------ model access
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

    # ------------------------------------------------------------------ contract
    def _apply(self, applied: FloatArray) -> Observation:
        tracker = self._tracker
        assert tracker is not None and self._scene is not None
        self._applied = applied.copy()
        self._hold_commands(applied)
        self._advance_period(self._substeps, tracker)
        self._check_finite()
        return self._observe(self._scan(self._scene))

    def _advance_period(self, steps: int, tracker: SimulatedTracker) -> None:
        """One control period of ``steps`` physics steps, the tracker taking its frames on
        the way (at most one per step). Subclasses that step many steps at once override
        this and take the same frames."""
        data = self.data
        remaining = steps
        while remaining > 0:
            until_frame = math.ceil((tracker.next_time_s() - data.time) / self._timestep_s - 1e-6)
            chunk = max(1, min(remaining, until_frame))
            self._advance(chunk)
            remaining -= chunk
            if tracker.due(float(data.time)):
                self._capture()

    def _close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        self._data = None

    def _warning_stats(self) -> list[Any]:
        """MuJoCo's warning counters of the current data, as live views (reading
        ``data.warning`` builds new wrappers every time, which costs more than a step)."""
        data = self.data
        if self._warning_source is not data:
            self._warning_views = [data.warning[i] for i in range(len(data.warning))]
            self._warning_source = data
        return self._warning_views

    def _warning_numbers(self) -> np.ndarray:
        return np.array([stat.number for stat in self._warning_stats()], dtype=int)

    def _forget_warnings(self) -> None:
        """After ``mj_resetData`` (which clears MuJoCo's warning counters)."""
        self._warning_counts = np.zeros(len(_WARNING_NAMES), dtype=int)

    def _start_tracking(self, scene: Scene) -> Observation:
        """At the end of a reset: time 0, no events reported yet, a fresh tracker."""
        data = self.data
        data.time = 0.0
        self._reported = set()
        self._warning_counts = self._warning_numbers()
        self._tracker = SimulatedTracker(self._tracker_config, scene.names, scene.seed)
        self._capture()
        return self._observe(self._scan(scene))

    # ------------------------------------------------------------------ queries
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
    def _check_finite(self) -> None:
        """Raise if the state is non-finite, or MuJoCo met a bad value and reset it itself
        (it does that silently on NaN/huge qpos, qvel or qacc)."""
        data = self.data
        counts = self._warning_counts
        bad = [
            name
            for name in _DIVERGENCE_WARNINGS
            if self._warning_stats()[(i := _WARNING_INDEX[name])].number > counts[i]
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
        bodies = self.built.object_body
        self._tracker.capture_arrays(
            float(self.data.time), self.data.xpos[bodies], self.data.xquat[bodies]
        )

    def _scan(self, scene: Scene) -> tuple[Event, ...]:
        """The object events of the backend, then MuJoCo's new warnings."""
        events: list[Event] = []
        time_s = float(self.data.time)
        self._scan_objects(scene, events, time_s)
        counts = self._warning_numbers()
        for index in np.flatnonzero(counts > self._warning_counts):
            warning = _WARNING_NAMES.get(int(index), str(index))
            events.append(
                Event(
                    time_s,
                    "solver_warning",
                    f"MuJoCo warning {warning} ({counts[index] - self._warning_counts[index]} new)",
                    {"warning": warning, "count": int(counts[index])},
                )
            )
        self._warning_counts = counts
        return tuple(events)

    def _report(
        self, events: list[Event], name: str, kind: str, time_s: float, pos: FloatArray
    ) -> None:
        """Add the event ``kind`` for object ``name`` unless it was reported since the reset."""
        if (name, kind) in self._reported:
            return
        self._reported.add((name, kind))
        events.append(
            Event(
                time_s,
                kind,
                f"object {name!r} {_EVENT_TEXT[kind]} at ({pos[0]:.3f}, {pos[1]:.3f}, "
                f"{pos[2]:.3f}) m",
                {"object": name, "position": [float(v) for v in pos]},
            )
        )

    def _observe(self, events: tuple[Event, ...]) -> Observation:
        assert self._tracker is not None
        return Observation(
            time_s=float(self.data.time),
            objects=self._tracker.latest(),
            actuator_heights=self.actuator_heights(),
            applied_commands=self._applied.copy(),
            events=events,
        )

"""The Platform contract: the one seam between controllers and backends.

A controller sees every backend (MuJoCo fabric simulation, mock, real hardware) the same way:

- :meth:`Platform.reset` sets up a :class:`Scene` (objects and where they start) with a level
  surface and returns the first :class:`Observation`;
- :meth:`Platform.apply` takes one actuator height command per actuator (metres relative to
  the rest height, positive up), clamps it to the stroke, holds it for one control period
  (default 0.1 s; the simulation does its 1 kHz substeps inside) and returns the observation
  at the end of that period. What was actually applied is returned in
  :attr:`Observation.applied_commands` and reported as an event when it differs;
- :meth:`Platform.close` releases the backend; a platform is also a context manager.

Observations carry what a real platform can know: time, tracked object poses (each like a
motion-capture frame: a validity flag and the timestamp of the frame it came from) and
measured actuator heights, plus the events the backend detected during the period.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mantagrid.dead_actuators import DeadActuators
from mantagrid.errors import PlatformError, SceneError
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec

FloatArray = NDArray[np.float64]

DEFAULT_CONTROL_PERIOD_S = 0.1
DEFAULT_STROKE_M = 0.2
DEFAULT_REST_HEIGHT_M = 0.7


@dataclass(frozen=True)
class ActuatorLimits:
    """Stroke of every actuator, relative to the rest height (metres, +z up)."""

    lower_m: float = -DEFAULT_STROKE_M
    upper_m: float = DEFAULT_STROKE_M
    rest_height_m: float = DEFAULT_REST_HEIGHT_M

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lower_m) and math.isfinite(self.upper_m)):
            raise PlatformError("actuator limits must be finite")
        if not self.lower_m < 0.0 < self.upper_m:
            raise PlatformError(
                f"actuator limits must satisfy lower < 0 < upper, got "
                f"[{self.lower_m}, {self.upper_m}] m"
            )


@dataclass(frozen=True)
class PlacedObject:
    """An object and where it starts (platform frame, metres, yaw about +z in radians)."""

    spec: ObjectSpec
    x: float
    y: float
    yaw_rad: float = 0.0

    @property
    def name(self) -> str:
        return self.spec.name


def check_fits(spec: ObjectSpec, layout: Layout) -> None:
    """Raise :class:`SceneError` unless ``spec`` fits in one module of ``layout``.

    The rule: the object's largest horizontal extent (:attr:`ObjectSpec.extent_m`, at any
    yaw) must be smaller than a module's side (the grid's pitch). A bigger object always
    rests on two modules at once: no module can hold it, pass it or position it.
    """
    if spec.extent_m >= layout.pitch_m:
        raise SceneError(
            f"object {spec.name!r} is {spec.extent_m:.3g} m across (its largest horizontal "
            f"extent), not smaller than a module's side of {layout.pitch_m:g} m: an object "
            "must fit in one module"
        )


@dataclass(frozen=True)
class Scene:
    """What a platform is reset to: objects at their starting points on a level surface."""

    objects: tuple[PlacedObject, ...] = ()
    seed: int = 0

    def __post_init__(self) -> None:
        names = [obj.name for obj in self.objects]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise SceneError(
                f"object names in a scene must be unique; repeated: {', '.join(duplicates)} "
                "(rename one, for instance with mantagrid.objects.with_name)"
            )

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(obj.name for obj in self.objects)

    def validate_for(self, layout: Layout) -> None:
        """Raise :class:`SceneError` if an object does not fit in a module
        (:func:`check_fits`), starts outside the workspace or overlaps another."""
        for obj in self.objects:
            check_fits(obj.spec, layout)
            if not layout.contains(obj.x, obj.y):
                raise SceneError(
                    f"object {obj.name!r} starts at ({obj.x:g}, {obj.y:g}) m, outside the "
                    f"{layout.grid} workspace (x in ±{layout.width_m / 2:g}, "
                    f"y in ±{layout.height_m / 2:g})"
                )
        for i, a in enumerate(self.objects):
            for b in self.objects[i + 1 :]:
                gap = math.hypot(a.x - b.x, a.y - b.y)
                if gap < a.spec.footprint_radius_m + b.spec.footprint_radius_m:
                    raise SceneError(
                        f"objects {a.name!r} and {b.name!r} overlap at their start points "
                        f"({gap:.3f} m apart)"
                    )


@dataclass(frozen=True)
class TrackedPose:
    """One object's pose as a tracker reports it (platform frame)."""

    name: str
    position: FloatArray
    """(x, y, z) in metres."""
    quaternion: FloatArray
    """(w, x, y, z), unit."""
    valid: bool
    """False when the tracker lost the object in this frame; the pose is then the last good one."""
    timestamp_s: float
    """Time of the frame the pose comes from (platform clock)."""

    @property
    def xy(self) -> tuple[float, float]:
        return (float(self.position[0]), float(self.position[1]))


class TrackedPoses(Mapping[str, TrackedPose]):
    """The poses of one frame, by object name, held as arrays: a :class:`TrackedPose` is
    made when it is looked up (on 9x9 with 81 objects, making all of them every control
    period cost more than a tenth of MuJoCo's time), and then kept. :attr:`positions` and
    friends give the whole frame at once, in :attr:`names` order, for vectorised code."""

    __slots__ = ("_index", "_made", "names", "positions", "quaternions", "stamps", "valid")

    def __init__(
        self,
        names: tuple[str, ...],
        index: Mapping[str, int],
        positions: FloatArray,
        quaternions: FloatArray,
        valid: Sequence[bool],
        stamps: Sequence[float],
    ) -> None:
        self.names = names
        self._index = index
        self.positions = positions
        """(n, 3) positions, in :attr:`names` order (the poses' arrays are rows of it)."""
        self.quaternions = quaternions
        self.valid = tuple(valid)
        self.stamps = tuple(stamps)
        self._made: dict[str, TrackedPose] = {}

    def __getitem__(self, name: str) -> TrackedPose:
        pose = self._made.get(name)
        if pose is None:
            i = self._index[name]  # KeyError for an unknown name, as a dict
            pose = TrackedPose(
                name, self.positions[i], self.quaternions[i], self.valid[i], self.stamps[i]
            )
            self._made[name] = pose
        return pose

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __repr__(self) -> str:
        return f"TrackedPoses({dict(self.items())!r})"


@dataclass(frozen=True)
class Observation:
    """What a controller knows at the end of a control period."""

    time_s: float
    objects: Mapping[str, TrackedPose]
    actuator_heights: FloatArray
    """Measured heights relative to the rest height, one per actuator (metres)."""
    applied_commands: FloatArray
    """Commands in force after clamping, one per actuator (metres)."""
    events: tuple[Event, ...] = ()
    """Events detected during the period that ended with this observation."""

    def pose(self, name: str) -> TrackedPose:
        try:
            return self.objects[name]
        except KeyError:
            raise PlatformError(
                f"no tracked object {name!r}; tracked: {', '.join(self.objects) or 'none'}"
            ) from None


class Platform(ABC):
    """Base of every backend. Subclasses implement :meth:`_reset` and :meth:`_apply`."""

    def __init__(
        self,
        layout: Layout,
        limits: ActuatorLimits | None = None,
        control_period_s: float = DEFAULT_CONTROL_PERIOD_S,
    ) -> None:
        if not (math.isfinite(control_period_s) and 0.001 <= control_period_s <= 10.0):
            raise PlatformError(
                f"control period {control_period_s!r} s out of range (0.001 to 10 s)"
            )
        self.layout = layout
        self.limits = limits or ActuatorLimits()
        self.control_period_s = control_period_s
        self._closed = False
        self._scene: Scene | None = None
        self._dead = DeadActuators(layout)
        self._last_applied = np.zeros(layout.n_actuators)
        self._newly_dead: dict[int, float] = {}

    # ------------------------------------------------------------------ public contract
    @property
    def n_actuators(self) -> int:
        return self.layout.n_actuators

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def scene(self) -> Scene | None:
        return self._scene

    @property
    def dead_actuators(self) -> DeadActuators:
        """The actuators that no longer move and where each is stuck (none by default)."""
        return self._dead

    def mark_dead(
        self, actuators: Iterable[int], stuck_m: Mapping[int, float] | None = None
    ) -> DeadActuators:
        """Mark ``actuators`` dead: from now on each holds its stuck height (``stuck_m``,
        default the height last commanded, rest before any command) whatever is commanded,
        as a failed stepper does. Controllers read :attr:`dead_actuators` to plan around; the
        next observation carries an ``actuator_dead`` event naming them (a controller already
        running learns of them there)."""
        last = self._last_applied
        stuck = dict(self._dead.stuck_m)
        for actuator in actuators:
            self.layout.actuator_rc(actuator)  # raises for an unknown actuator
            given = None if stuck_m is None else stuck_m.get(actuator)
            height = float(last[actuator]) if given is None else float(given)
            stuck[actuator] = min(self.limits.upper_m, max(self.limits.lower_m, height))
            self._newly_dead[actuator] = stuck[actuator]
        self._dead = DeadActuators(self.layout, stuck)
        return self._dead

    def reset(self, scene: Scene) -> Observation:
        """Set up ``scene`` on a level surface and return the first observation."""
        self._check_open()
        scene.validate_for(self.layout)
        observation = self._reset(scene)
        self._scene = scene
        self._last_applied = np.zeros(self.n_actuators)
        return observation

    def apply(self, commands: ArrayLike) -> Observation:
        """Hold the (clamped) commands for one control period; return the observation."""
        self._check_open()
        if self._scene is None:
            raise PlatformError("apply() before reset(): reset the platform to a scene first")
        requested = self.check_commands(commands)
        applied = np.clip(requested, self.limits.lower_m, self.limits.upper_m)
        if self._dead:
            ids = list(self._dead.ids)
            applied[ids] = [self._dead.stuck_m[a] for a in ids]
            requested = requested.copy()
            requested[ids] = applied[ids]  # not a clamp: the actuator is dead
        self._last_applied = applied
        observation = self._apply(applied)
        clamped = np.flatnonzero(applied != requested)
        if self._newly_dead:
            observation = _with_event(observation, self._dead_event(observation.time_s))
        if clamped.size:
            event = Event(
                time_s=observation.time_s,
                kind="command_clamped",
                message=f"{clamped.size} command(s) clamped to the stroke "
                f"[{self.limits.lower_m:g}, {self.limits.upper_m:g}] m",
                data={
                    "actuators": clamped.tolist(),
                    "requested_m": requested[clamped].tolist(),
                    "applied_m": applied[clamped].tolist(),
                },
            )
            observation = _with_event(observation, event)
        return observation

    def _dead_event(self, time_s: float) -> Event:
        newly, self._newly_dead = self._newly_dead, {}
        names = ", ".join(f"A{a} (stuck at {h:+.3f} m)" for a, h in sorted(newly.items()))
        return Event(
            time_s=time_s,
            kind="actuator_dead",
            message=f"dead: {names}",
            data={"actuators": sorted(newly), "stuck_m": {str(a): h for a, h in newly.items()}},
        )

    def true_positions(self) -> dict[str, FloatArray]:
        """Ground-truth object positions (simulated backends); the rest raise."""
        raise PlatformError(f"{type(self).__name__} has no ground truth: use the observations")

    def level(self) -> FloatArray:
        """The all-zero command: every actuator at its rest height."""
        return np.zeros(self.n_actuators)

    def check_commands(self, commands: ArrayLike) -> FloatArray:
        """Validate a command vector's shape and finiteness (before clamping)."""
        try:
            arr = np.asarray(commands, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise PlatformError("commands must be numbers, one per actuator") from None
        if arr.shape != (self.n_actuators,):
            raise PlatformError(
                f"expected {self.n_actuators} commands (one per actuator of the "
                f"{self.layout.grid} grid), got {arr.size}"
            )
        if not np.all(np.isfinite(arr)):
            raise PlatformError("commands must be finite (got NaN or infinity)")
        return arr

    def close(self) -> None:
        if not self._closed:
            self._close()
            self._closed = True

    def __enter__(self) -> Platform:
        self._check_open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def describe(self) -> dict[str, Any]:
        """Backend settings for a run folder's resolved config."""
        info: dict[str, Any] = {
            "backend": type(self).__name__,
            "grid": self.layout.grid,
            "pitch_m": self.layout.pitch_m,
            "control_period_s": self.control_period_s,
            "limits": {
                "lower_m": self.limits.lower_m,
                "upper_m": self.limits.upper_m,
                "rest_height_m": self.limits.rest_height_m,
            },
        }
        if self._dead:
            info["dead_actuators"] = {f"A{a}": h for a, h in sorted(self._dead.stuck_m.items())}
        return info

    # ------------------------------------------------------------------ for subclasses
    def _check_open(self) -> None:
        if self._closed:
            raise PlatformError(f"{type(self).__name__} is closed")

    @abstractmethod
    def _reset(self, scene: Scene) -> Observation:
        """Set up the scene; the scene is already validated against the layout."""

    @abstractmethod
    def _apply(self, applied: FloatArray) -> Observation:
        """Hold the already clamped commands for one control period."""

    def _close(self) -> None:  # noqa: B027 - optional hook
        """Release resources; called once."""


def commands_from_mapping(
    platform_or_layout: Platform | Layout, heights: Mapping[int, float], default: float = 0.0
) -> FloatArray:
    """A full command vector from {actuator id: height}, the rest at ``default``."""
    layout = (
        platform_or_layout.layout
        if isinstance(platform_or_layout, Platform)
        else platform_or_layout
    )
    commands = np.full(layout.n_actuators, default, dtype=float)
    for actuator, height in heights.items():
        layout.actuator_xy(actuator)  # raises for an unknown actuator
        commands[actuator] = height
    return commands


def _with_event(observation: Observation, event: Event) -> Observation:
    """``observation`` with ``event`` first among its events."""
    return Observation(
        time_s=observation.time_s,
        objects=observation.objects,
        actuator_heights=observation.actuator_heights,
        applied_commands=observation.applied_commands,
        events=(event, *observation.events),
    )

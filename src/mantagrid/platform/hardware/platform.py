"""The real platform behind the Platform contract: actuator boards and motion capture.

:class:`HardwarePlatform` drives the boards through an
:class:`~mantagrid.drivers.bus.ActuatorBus` and reads object poses from a
:class:`~mantagrid.mocap.tracker.MocapTracker`. It creates neither: a
``bus_factory`` and a ``tracker_factory`` do (the defaults open the configured serial ports
and NatNet server; tests pass emulated ones), when the first :meth:`reset` connects.

**Reset** (:meth:`Platform.reset`) does not place objects (a person does). It

1. connects (first reset) or reconnects boards that are down, homes them
   (``platform.homing``), asks every board who it is (``ID``) and refuses latched faults;
2. levels every actuator and waits until the measured heights are within
   ``platform.level_tolerance_m`` of rest (or raises after ``platform.level_timeout_s``);
3. checks that every scene object has a rigid body in ``mocap.objects`` and is tracked
   within ``platform.tracking_timeout_s`` (else :class:`~mantagrid.errors.SceneError`),
   and reports a ``start_mismatch`` event for an object tracked further than
   ``platform.start_tolerance_m`` from its scene start.

**Apply** sends the heights, waits for the end of the control period on the wall clock
(``platform.pace``; a late period is a ``control_overrun`` event), reads the measured
heights (a latched fault raises) and the poses (``MocapTracker.poses(now)``: validity as
the tracker decides; timestamps converted to the platform clock, 0 at reset).
Observation times are nominal: ``k * control_period_s``.

**Faults** (the table is in ``docs/hardware/platform.md``): anything that stops a run
(a board gone, a stall, an encoder fault, a refused command, Ctrl-C, any other exception
inside reset or apply) first brings every actuator to a safe stop
(:meth:`ActuatorBus.stop_all`: every board holds where it is) and is logged as an event in
:attr:`HardwarePlatform.fault_log`, then raised. Damaged frames the driver's retries absorb
and mocap dropouts are events in the observation, and the run goes on.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from mantagrid.drivers.board import BoardConnection, home_boards
from mantagrid.drivers.bus import ActuatorBus, ActuatorState, SetHeightsResult, StopReport
from mantagrid.drivers.config import HardwareConfig
from mantagrid.drivers.protocol import AxisFlag
from mantagrid.errors import (
    BoardDisconnectedError,
    BoardError,
    BoardRefusedError,
    EncoderFaultError,
    HardwareError,
    SceneError,
    SerialProtocolError,
    StalledActuatorError,
)
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.mocap.tracker import MocapConfig, MocapTracker
from mantagrid.platform.base import (
    FloatArray,
    Observation,
    Platform,
    Scene,
    TrackedPose,
)
from mantagrid.platform.hardware.config import HardwarePlatformConfig
from mantagrid.platform.hardware.monitors import LinkMonitor, TrackingMonitor
from mantagrid.platform.hardware.pacing import LoopStats, Pacer

log = logging.getLogger(__name__)

Clock = Callable[[], float]
BusFactory = Callable[[HardwareConfig], ActuatorBus]
"""``factory(hardware_config)`` -> a bus, not connected yet."""
TrackerFactory = Callable[[MocapConfig, Clock], MocapTracker]
"""``factory(mocap_config, clock)`` -> a tracker, not started yet, timing with ``clock``."""

_FAULT_KINDS: tuple[tuple[type[BaseException], str], ...] = (
    (BoardDisconnectedError, "board_disconnected"),
    (StalledActuatorError, "actuator_stalled"),
    (EncoderFaultError, "encoder_fault"),
    (BoardRefusedError, "board_refused"),
    (SerialProtocolError, "link_failed"),
    (KeyboardInterrupt, "interrupted"),
)


def default_bus_factory(config: HardwareConfig) -> ActuatorBus:
    """The boards of ``config`` on their serial ports (pyserial)."""
    return ActuatorBus(config)


def default_tracker_factory(config: MocapConfig, clock: Clock) -> MocapTracker:
    """A NatNet client for the server of ``config``."""
    return MocapTracker(config, clock=clock)


def _fault_kind(exc: BaseException) -> str:
    for cls, kind in _FAULT_KINDS:
        if isinstance(exc, cls):
            return kind
    return "platform_fault"


class HardwarePlatform(Platform):
    """Boards plus motion capture as a :class:`Platform` (see the module docstring)."""

    def __init__(
        self,
        layout: Layout,
        config: HardwarePlatformConfig,
        *,
        bus_factory: BusFactory = default_bus_factory,
        tracker_factory: TrackerFactory = default_tracker_factory,
        clock: Clock = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        config.check_layout(layout)
        settings = config.platform
        super().__init__(
            layout, limits=config.actuator_limits(), control_period_s=settings.control_period_s
        )
        self.config = config
        self._bus_factory = bus_factory
        self._tracker_factory = tracker_factory
        self._clock = clock
        self._sleep = sleep
        self._bus: ActuatorBus | None = None
        self._tracker: MocapTracker | None = None
        self._pacer = Pacer(
            settings.control_period_s,
            pace=settings.pace,
            tolerance_s=settings.overrun_tolerance_s,
            clock=clock,
            sleep=sleep,
        )
        self._links = LinkMonitor()
        self._tracking = TrackingMonitor(config.mocap.objects)
        self.stats = LoopStats()
        """Achieved control periods and command round trips since the last reset."""
        self.fault_log: list[Event] = []
        """Every fault event (also those of an apply or reset that raised), in order."""
        self.last_stop: StopReport | None = None
        """What the last safe stop reached (which boards acknowledged, which could not)."""
        self._periods = 0
        self._epoch = 0.0
        self._last_observed = 0.0
        self._applied = np.zeros(self.n_actuators)

    # ------------------------------------------------------------------ public extras
    @property
    def bus(self) -> ActuatorBus | None:
        """The actuator bus once connected."""
        return self._bus

    @property
    def tracker(self) -> MocapTracker | None:
        """The mocap tracker once connected."""
        return self._tracker

    @property
    def time_s(self) -> float:
        return self._periods * self.control_period_s

    def connect(self) -> None:
        """Open every board, home them, start the tracker (the first reset calls this)."""
        self._check_open()
        if self._bus is None:
            bus = self._bus_factory(self.config.hardware)
            try:
                bus.connect()
                self._home(list(bus.connections.values()))
            except BaseException:
                with contextlib.suppress(Exception):
                    bus.stop_all()
                bus.close()
                raise
            self._bus = bus
        if self._tracker is None:
            tracker = self._tracker_factory(self.config.mocap, self._clock)
            try:
                tracker.start()
            except BaseException:
                tracker.close()
                raise
            self._tracker = tracker

    def safe_stop(self, reason: str = "requested", *, fault: bool = True) -> StopReport | None:
        """Tell every board to stop and hold; never raises for a board that is gone.

        The stop is a ``safe_stop`` event in :attr:`fault_log` when ``fault`` (an orderly
        :meth:`close` is only logged).
        """
        bus = self._bus
        if bus is None:
            return None
        self._abandon_requests(bus)
        try:
            report = bus.stop_all()
        except Exception as exc:  # pragma: no cover - stop_all absorbs link errors
            log.error("safe stop (%s) failed: %s", reason, exc)
            return None
        self.last_stop = report
        unreachable = ", ".join(report.unreachable) or "none"
        event = Event(
            time_s=self.time_s,
            kind="safe_stop",
            message=f"every board told to stop ({reason}); acknowledged: "
            f"{', '.join(report.stopped) or 'none'}; unreachable: {unreachable}",
            data={
                "reason": reason,
                "stopped": list(report.stopped),
                "unreachable": dict(report.unreachable),
            },
        )
        if fault or report.unreachable:
            self._fault(event)
        else:
            log.info("%s", event.message)
        return report

    def clear_faults(self) -> None:
        """After fixing a stall or an encoder fault: clear the latched faults, enable all."""
        bus = self._require_bus()
        bus.clear_faults()
        bus.enable_all()

    def describe(self) -> dict[str, Any]:
        return {
            **super().describe(),
            "hardware": self.config.hardware.model_dump(mode="json", exclude={"mocap"}),
            "mocap": self.config.mocap.model_dump(mode="json"),
            "platform": self.config.platform.model_dump(mode="json"),
            "source": self.config.source,
        }

    # ------------------------------------------------------------------ Platform hooks
    def _reset(self, scene: Scene) -> Observation:
        self._periods = 0
        try:
            self.connect()
            bus = self._require_bus()
            self._ensure_boards(bus)
            states = self._level(bus)
            poses, events = self._check_scene(scene)
        except BaseException as exc:
            self._fail(exc, "reset")
            raise
        self._links.baseline(bus)
        self._tracking.reset()
        self.stats.clear()
        self._applied = np.zeros(self.n_actuators)
        self._epoch = self._pacer.restart()
        self._last_observed = self._epoch
        return Observation(
            time_s=0.0,
            objects=self._platform_clock(poses, scene),
            actuator_heights=self._heights(states),
            applied_commands=self._applied.copy(),
            events=tuple(events),
        )

    def _apply(self, applied: FloatArray) -> Observation:
        bus = self._require_bus()
        tracker = self._require_tracker()
        scene = self.scene
        assert scene is not None  # Platform.apply checks
        events: list[Event] = []
        time_s = (self._periods + 1) * self.control_period_s
        try:
            started = self._clock()
            result = self._set_heights(bus, applied, time_s)
            sent = self._clock()
            late = self._pacer.wait()
            if late is not None:
                self.stats.overruns += 1
                events.append(
                    Event(
                        time_s=time_s,
                        kind="control_overrun",
                        message=f"control period overran by {late * 1e3:.1f} ms "
                        f"(period {self.control_period_s * 1e3:.0f} ms)",
                        data={"late_s": late},
                    )
                )
            reading = self._clock()
            states = bus.read_states()
            self._check_faults(bus, states, time_s)
            now = self._clock()
            poses = tracker.poses(now)
        except BaseException as exc:
            self._fail(exc, "apply", time_s)
            raise
        self._periods += 1
        self.stats.record(now - self._last_observed, (sent - started) + (now - reading))
        self._last_observed = now
        in_force = applied.copy()
        if result.clamped:
            for actuator, (_, value) in result.clamped.items():
                in_force[actuator] = value
            events.append(
                Event(
                    time_s=time_s,
                    kind="soft_limit_clamped",
                    message=f"{len(result.clamped)} target(s) clamped to an axis' soft limits",
                    data={"actuators": sorted(result.clamped)},
                )
            )
        self._applied = in_force
        events.extend(self._links.events(bus, time_s))
        events.extend(self._watchdog_events(states, time_s))
        frame = tracker.client.latest_frame()
        age = None if frame is None else now - frame.received_at_s
        events.extend(
            self._tracking.events(
                poses, scene.names, age, self.config.mocap.staleness_limit_s, time_s
            )
        )
        for event in events:
            if event.kind != "soft_limit_clamped":
                self._fault(event)
        return Observation(
            time_s=time_s,
            objects=self._platform_clock(poses, scene),
            actuator_heights=self._heights(states),
            applied_commands=in_force.copy(),
            events=tuple(events),
        )

    def _close(self) -> None:
        try:
            if self._bus is not None:
                self.safe_stop("close", fault=False)
        finally:
            bus, self._bus = self._bus, None
            tracker, self._tracker = self._tracker, None
            if bus is not None:
                bus.close()
            if tracker is not None:
                tracker.close()

    # ------------------------------------------------------------------ reset steps
    def _home(self, connections: list[BoardConnection]) -> None:
        settings = self.config.platform
        if settings.homing == "none":
            return
        home_boards(
            connections,
            settings.homing,
            position_m=settings.zero_position_m,
            timeout_s=settings.homing_timeout_s,
            clock=self._clock,
        )

    def _ensure_boards(self, bus: ActuatorBus) -> None:
        """Reconnect (and home) boards that are down, identify every board, refuse faults."""
        down = [conn for conn in bus.connections.values() if not conn.connected]
        for conn in down:
            log.warning("board %s on %s is down: reconnecting", conn.board_id, conn.port)
            conn.open()
        self._home(down)
        for conn in bus.connections.values():
            try:
                identity = conn.identify()
            except BoardDisconnectedError:
                # unplugged and plugged back while nothing was sent: the host's end still
                # looked open; reconnect once (an Uno resets on open) and home it again
                log.warning("board %s on %s was lost: reconnecting", conn.board_id, conn.port)
                conn.reconnect()
                self._home([conn])
                identity = conn.identify()
            if identity.board_id != conn.board_id:
                raise BoardError(
                    f"the board on {conn.port} now says it is {identity.board_id!r}, "
                    f"expected {conn.board_id!r}"
                )
        bus.check_faults(bus.read_states())  # a latched fault: stop all, raise, clear_faults()

    def _level(self, bus: ActuatorBus) -> dict[int, ActuatorState]:
        settings = self.config.platform
        level = dict.fromkeys(range(self.n_actuators), 0.0)
        poll_s = 1.0 / self.config.hardware.poll_rate_hz
        deadline = self._clock() + settings.level_timeout_s
        while True:
            bus.set_heights(level)
            states = bus.read_states()
            bus.check_faults(states)
            off = {
                a: s.height_m
                for a, s in states.items()
                if abs(s.height_m) > settings.level_tolerance_m or AxisFlag.MOVING in s.flags
            }
            if not off:
                return states
            if self._clock() >= deadline:
                where = ", ".join(f"{a} at {h:+.4f} m" for a, h in sorted(off.items()))
                raise HardwareError(
                    f"the surface did not level within {settings.level_timeout_s:g} s "
                    f"(tolerance {settings.level_tolerance_m:g} m): actuator(s) {where}"
                )
            self._sleep(poll_s)

    def _check_scene(self, scene: Scene) -> tuple[dict[str, TrackedPose], list[Event]]:
        settings = self.config.platform
        bodies = self.config.mocap.objects
        unmapped = [name for name in scene.names if name not in bodies]
        if unmapped:
            raise SceneError(
                f"object(s) {', '.join(unmapped)} have no rigid body in the mocap config "
                f"(mocap.objects maps: {', '.join(bodies) or 'nothing'})"
            )
        tracker = self._require_tracker()
        deadline = self._clock() + settings.tracking_timeout_s
        while True:
            poses = tracker.poses(self._clock())
            unseen = [name for name in scene.names if not poses[name].valid]
            if not unseen:
                break
            if self._clock() >= deadline:
                which = ", ".join(f"{name} (rigid body {bodies[name]!r})" for name in unseen)
                raise SceneError(
                    f"the motion capture does not see {which} within "
                    f"{settings.tracking_timeout_s:g} s: put the object on the platform and "
                    "check that Motive tracks its rigid body"
                )
            self._sleep(0.02)
        events = []
        for obj in scene.objects:
            x, y = poses[obj.name].xy
            distance = math.hypot(x - obj.x, y - obj.y)
            if distance > settings.start_tolerance_m:
                events.append(
                    Event(
                        time_s=0.0,
                        kind="start_mismatch",
                        message=f"{obj.name} is tracked at ({x:.3f}, {y:.3f}) m, "
                        f"{distance:.3f} m from its scene start ({obj.x:.3f}, {obj.y:.3f}) m "
                        f"(tolerance {settings.start_tolerance_m:g} m)",
                        data={
                            "object": obj.name,
                            "expected": [obj.x, obj.y],
                            "tracked": [x, y],
                            "distance_m": distance,
                        },
                    )
                )
        return poses, events

    # ------------------------------------------------------------------ helpers
    def _require_bus(self) -> ActuatorBus:
        if self._bus is None:
            raise HardwareError("the hardware platform is not connected: reset() it first")
        return self._bus

    def _require_tracker(self) -> MocapTracker:
        if self._tracker is None:
            raise HardwareError("the hardware platform is not connected: reset() it first")
        return self._tracker

    def _set_heights(
        self, bus: ActuatorBus, applied: FloatArray, time_s: float
    ) -> SetHeightsResult:
        """Send the heights; a stall the boards report on the way is degraded as in
        :meth:`_check_faults` (then the heights go again, the dead at their stuck height)."""
        try:
            return bus.set_heights({a: float(applied[a]) for a in range(self.n_actuators)})
        except StalledActuatorError as stall:
            if not self._degrade(bus, stall, bus.read_states(), time_s):
                raise
        for actuator, height in self.dead_actuators.stuck_m.items():
            applied[actuator] = height
        return bus.set_heights({a: float(applied[a]) for a in range(self.n_actuators)})

    def _check_faults(
        self, bus: ActuatorBus, states: Mapping[int, ActuatorState], time_s: float
    ) -> None:
        """A latched fault raises (every board stopped), except a stall under
        ``platform.on_stall: degrade`` (:meth:`_degrade`)."""
        try:
            bus.check_faults(states)
        except StalledActuatorError as stall:
            if not self._degrade(bus, stall, states, time_s):
                raise

    def _degrade(
        self,
        bus: ActuatorBus,
        stall: StalledActuatorError,
        states: Mapping[int, ActuatorState],
        time_s: float,
    ) -> bool:
        """Under ``platform.on_stall: degrade``: mark the stalled actuators dead where they
        stopped, clear the faults and enable the boards again; the run goes on (the next
        observation's ``actuator_dead`` event tells the controllers). False otherwise."""
        if self.config.platform.on_stall != "degrade" or not stall.actuators:
            return False
        heights = self._heights(states)
        self.mark_dead(stall.actuators, {a: float(heights[a]) for a in stall.actuators})
        self._fault(
            Event(
                time_s=time_s,
                kind="actuator_stalled",
                message=f"{stall} (platform.on_stall: degrade: marked dead, going on)",
                data={"actuators": list(stall.actuators), "degraded": True},
            )
        )
        bus.clear_faults()
        bus.enable_all()
        return True

    def _heights(self, states: Mapping[int, ActuatorState]) -> FloatArray:
        return np.array([states[a].height_m for a in range(self.n_actuators)], dtype=float)

    def _platform_clock(
        self, poses: Mapping[str, TrackedPose], scene: Scene
    ) -> dict[str, TrackedPose]:
        """The scene's poses with timestamps on the platform clock (0 at reset)."""
        return {
            name: TrackedPose(
                name,
                poses[name].position,
                poses[name].quaternion,
                poses[name].valid,
                poses[name].timestamp_s - self._epoch,
            )
            for name in scene.names
        }

    def _watchdog_events(self, states: Mapping[int, ActuatorState], time_s: float) -> list[Event]:
        stopped = sorted(a for a, s in states.items() if AxisFlag.WATCHDOG in s.flags)
        if not stopped:
            return []
        return [
            Event(
                time_s=time_s,
                kind="watchdog_stop",
                message=f"actuator(s) {', '.join(map(str, stopped))} were stopped by their "
                "board's watchdog (the host was silent too long); the new targets resume them",
                data={"actuators": stopped},
            )
        ]

    def _fault(self, event: Event) -> None:
        self.fault_log.append(event)
        log.warning("%s at %.2f s: %s", event.kind, event.time_s, event.message)

    def _fail(self, exc: BaseException, where: str, time_s: float | None = None) -> None:
        """Log ``exc`` as a fault event and bring every actuator to a safe stop."""
        kind = _fault_kind(exc)
        self._fault(
            Event(
                time_s=self.time_s if time_s is None else time_s,
                kind=kind,
                message=f"{where}: {type(exc).__name__}: {exc}",
                data={"where": where, "error": type(exc).__name__},
            )
        )
        self.safe_stop(f"{kind} in {where}")

    @staticmethod
    def _abandon_requests(bus: ActuatorBus) -> None:
        """Finish requests an interrupted exchange left in flight, so STOP can be sent."""
        for conn in bus.connections.values():
            conn.link.abandon()

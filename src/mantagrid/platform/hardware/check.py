"""Is the rig ready? Connect to every board and to the mocap and report what is there.

:func:`check_rig` is what ``mantagrid hw check`` runs. It opens every board on its own (a
missing board does not hide the others), identifies it, reads its encoders, flags and
counters, closes it again, then connects to the motion capture and reads one pose per
configured object. Nothing moves: no target is sent (opening a port resets an Uno, so the
axes read NOT_HOMED, which is normal and not a fault).

The rig is ``ok`` when every board answered with no latched fault (STALL, ENCODER) and the
mocap tracks every configured object.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import asdict, dataclass, field
from typing import Any

from mantagrid.drivers.board import BoardConnection
from mantagrid.drivers.protocol import LATCHED_FAULTS, flag_names
from mantagrid.errors import HardwareConfigError, HardwareError, MocapError, SerialProtocolError
from mantagrid.platform.hardware.config import HardwarePlatformConfig
from mantagrid.platform.hardware.platform import (
    BusFactory,
    Clock,
    TrackerFactory,
    default_bus_factory,
    default_tracker_factory,
)


@dataclass
class BoardReport:
    """One board as ``hw check`` found it."""

    id: str
    port: str
    connected: bool = False
    firmware: str | None = None
    axes: int | None = None
    heights_m: dict[int, float] = field(default_factory=dict)
    """Actuator -> measured height relative to rest (not homed: relative to power-up)."""
    flags: dict[int, list[str]] = field(default_factory=dict)
    faults: dict[int, list[str]] = field(default_factory=dict)
    """Actuators with a latched fault (STALL, ENCODER)."""
    link_counters: dict[str, int] = field(default_factory=dict)
    firmware_counters: dict[str, int] | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.connected and self.error is None and not self.faults


@dataclass
class ObjectReport:
    """One configured object as the mocap sees it."""

    name: str
    rigid_body: int | str
    """As configured (an id, or a Motive name)."""
    rigid_body_id: int | None = None
    tracked: bool = False
    position_m: list[float] | None = None
    """Platform frame (the calibration applied)."""

    @property
    def ok(self) -> bool:
        return self.tracked


@dataclass
class RigReport:
    """Everything ``hw check`` found."""

    source: str
    boards: list[BoardReport]
    objects: list[ObjectReport]
    mocap_error: str | None = None
    natnet_version: str | None = None

    @property
    def ok(self) -> bool:
        return (
            self.mocap_error is None
            and all(b.ok for b in self.boards)
            and all(o.ok for o in self.objects)
        )

    def problems(self) -> list[str]:
        """One line per thing that is missing or faulty."""
        out = []
        for b in self.boards:
            if not b.connected or b.error:
                out.append(f"board {b.id} on {b.port}: {b.error or 'not connected'}")
            for actuator, names in sorted(b.faults.items()):
                out.append(f"board {b.id}: actuator {actuator} has a fault ({', '.join(names)})")
        if self.mocap_error:
            out.append(f"mocap: {self.mocap_error}")
        out.extend(
            f"object {o.name}: rigid body {o.rigid_body!r} not tracked"
            for o in self.objects
            if not o.tracked and not self.mocap_error
        )
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "ok": self.ok,
            "source": self.source,
            "boards": [{**asdict(b), "ok": b.ok} for b in self.boards],
            "objects": [{**asdict(o), "ok": o.ok} for o in self.objects],
            "mocap_error": self.mocap_error,
            "natnet_version": self.natnet_version,
            "problems": self.problems(),
        }


def _check_board(conn: BoardConnection, report: BoardReport) -> None:
    conn.finish_open()
    report.connected = True
    if conn.identity is not None:
        report.firmware = conn.identity.firmware
        report.axes = conn.identity.axes
    for state in conn.read_state():
        axis = conn.config.axes[state.axis]
        report.heights_m[axis.actuator] = axis.height_of(state.position_m)
        report.flags[axis.actuator] = list(flag_names(state.flags))
        if state.flags & LATCHED_FAULTS:
            report.faults[axis.actuator] = list(flag_names(state.flags & LATCHED_FAULTS))
    report.firmware_counters = conn.firmware_counters()


def check_rig(
    config: HardwarePlatformConfig,
    *,
    bus_factory: BusFactory = default_bus_factory,
    tracker_factory: TrackerFactory = default_tracker_factory,
    clock: Clock = time.monotonic,
) -> RigReport:
    """Connect to every board and to the mocap; see the module docstring."""
    bus = bus_factory(config.hardware)
    reports = {b.id: BoardReport(id=b.id, port=b.port) for b in config.hardware.boards}
    try:
        opened: list[BoardConnection] = []
        for conn in bus.connections.values():  # open every port first: the boards boot together
            try:
                conn.start_open()
                opened.append(conn)
            except (HardwareError, SerialProtocolError) as exc:
                reports[conn.board_id].error = str(exc)
        for conn in opened:
            report = reports[conn.board_id]
            try:
                _check_board(conn, report)
            except (HardwareError, SerialProtocolError) as exc:
                report.error = str(exc)
            report.link_counters = conn.link.counters.as_dict()
    finally:
        bus.close()

    objects = [
        ObjectReport(name=name, rigid_body=body) for name, body in config.mocap.objects.items()
    ]
    result = RigReport(
        source=config.source,
        boards=[reports[b.id] for b in config.hardware.boards],
        objects=objects,
    )
    tracker = tracker_factory(config.mocap, clock)
    try:
        tracker.start()
        poses = tracker.poses(clock())
        ids = tracker.rigid_body_ids
        version = tracker.client.version
        result.natnet_version = None if version is None else str(version)
        for obj in objects:
            pose = poses[obj.name]
            obj.rigid_body_id = ids.get(obj.name)
            obj.tracked = pose.valid
            if pose.valid:
                obj.position_m = [float(v) for v in pose.position]
    except (MocapError, HardwareError, HardwareConfigError) as exc:
        result.mocap_error = str(exc)  # no server, no frame, a rigid body name unknown
    finally:
        with contextlib.suppress(Exception):
            tracker.close()
    return result

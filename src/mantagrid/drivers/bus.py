"""All actuator boards as one map: actuator id -> height in metres (platform convention).

Heights are relative to the rest height, positive up, as everywhere in mantagrid. A board
reports its carriage position ``p`` in metres above the bottom end stop (0 to 0.4 m); the
bus maps it with the axis' ``offset_m`` from the hardware YAML: ``height = p + offset_m``
(default ``offset_m = -0.2``: the 0.4 m stroke becomes +-0.2 m). Targets go the other way
and are clamped into the axis' soft limits (reported in :class:`SetHeightsResult`).

Every board works at the same time: a command is sent to all boards first and the replies
are collected after, so nine boards take about as long as one.

Faults (see ``docs/hardware/actuators.md``): when :meth:`ActuatorBus.read_heights` finds a
latched fault (a stall or a lost encoder), or a board stops answering during any command,
the bus first tells every board to stop (they hold their position: the vertical axes must
not drop) and then raises :class:`~mantagrid.errors.StalledActuatorError`,
:class:`~mantagrid.errors.EncoderFaultError` or
:class:`~mantagrid.errors.BoardDisconnectedError`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Literal, TypeVar

from mantagrid.drivers.board import AxisState, BoardConnection, home_boards
from mantagrid.drivers.config import (
    AxisConfig,
    BoardConfig,
    HardwareConfig,
    load_hardware_config,
)
from mantagrid.drivers.link import PendingRequest, TransportFactory, open_serial
from mantagrid.drivers.protocol import AxisFlag, flag_names
from mantagrid.errors import (
    BoardDisconnectedError,
    BoardError,
    BoardRefusedError,
    EncoderFaultError,
    HardwareConfigError,
    HardwareError,
    SerialProtocolError,
    StalledActuatorError,
)

T = TypeVar("T")


@dataclass(frozen=True)
class ActuatorState:
    """One actuator, in the platform convention (heights relative to rest, metres)."""

    actuator: int
    board_id: str
    axis: int
    height_m: float
    target_m: float
    velocity_m_s: float
    flags: AxisFlag

    @property
    def stalled(self) -> bool:
        return AxisFlag.STALL in self.flags

    @property
    def encoder_fault(self) -> bool:
        return AxisFlag.ENCODER in self.flags

    @property
    def homed(self) -> bool:
        return not self.flags & (AxisFlag.NOT_HOMED | AxisFlag.HOMING)


@dataclass(frozen=True)
class SetHeightsResult:
    """What :meth:`ActuatorBus.set_heights` sent."""

    applied_m: Mapping[int, float]
    """Heights sent to the boards, per actuator."""
    clamped: Mapping[int, tuple[float, float]] = field(default_factory=dict)
    """Actuators whose request was outside the soft limits: (requested, applied)."""


@dataclass(frozen=True)
class StopReport:
    """Which boards acknowledged a stop."""

    stopped: tuple[str, ...]
    unreachable: Mapping[str, str]
    """Board id -> why it could not be told (its own watchdog stops it anyway)."""

    @property
    def all_stopped(self) -> bool:
        return not self.unreachable


@dataclass(frozen=True)
class BoardHealth:
    """One board's link and fault summary."""

    board_id: str
    port: str
    connected: bool
    saw_ready: bool
    counters: Mapping[str, int]
    """The driver's link counters (see :class:`~mantagrid.drivers.link.LinkCounters`)."""
    firmware_counters: Mapping[str, int] | None
    """The board's own counters (cks, mal, unk, ovf, ref, wdt) when asked for and reachable."""
    flags: Mapping[int, tuple[str, ...]]
    """Actuator -> names of the flags set at the last state read."""
    last_error: str | None

    @property
    def faults(self) -> Mapping[int, tuple[str, ...]]:
        """Actuators with a latched fault (STALL, ENCODER)."""
        return {
            a: names for a, names in self.flags.items() if "STALL" in names or "ENCODER" in names
        }


class ActuatorBus:
    """Many boards, one map of actuator heights (see the module docstring)."""

    def __init__(
        self,
        config: HardwareConfig,
        *,
        transport_factory: TransportFactory = open_serial,
        connections: Sequence[BoardConnection] | None = None,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.config = config
        self._clock = clock
        if connections is None:
            connections = [
                BoardConnection(
                    board,
                    timeouts=config.timeouts,
                    watchdog_s=config.watchdog_s,
                    transport_factory=transport_factory,
                    clock=clock,
                    sleep=sleep,
                )
                for board in config.boards
            ]
        self.connections: dict[str, BoardConnection] = {c.board_id: c for c in connections}
        if sorted(self.connections) != sorted(b.id for b in config.boards):
            raise HardwareConfigError("the connections given do not match the configured boards")
        self._where: dict[int, tuple[BoardConnection, int, AxisConfig]] = {}
        for board in config.boards:
            for index, axis in board.axes.items():
                self._where[axis.actuator] = (self.connections[board.id], index, axis)

    @classmethod
    def from_yaml(
        cls, path: str | Path, *, transport_factory: TransportFactory = open_serial
    ) -> ActuatorBus:
        """A bus for the boards of a hardware YAML (not connected yet)."""
        return cls(load_hardware_config(path), transport_factory=transport_factory)

    # ------------------------------------------------------------------ lifecycle
    def connect(self) -> None:
        """Open every board (ports first, so the boards boot in parallel), then configure."""
        try:
            for conn in self.connections.values():
                conn.start_open()
            for conn in self.connections.values():
                conn.finish_open()
        except Exception:
            self.close()
            raise

    def close(self) -> None:
        for conn in self.connections.values():
            conn.close()

    def __enter__(self) -> ActuatorBus:
        self.connect()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        try:
            self.stop_all()
        finally:
            self.close()

    @property
    def actuator_ids(self) -> tuple[int, ...]:
        return tuple(sorted(self._where))

    def height_limits(self, actuator: int) -> tuple[float, float]:
        """The soft limits of an actuator as heights (metres relative to rest)."""
        return self._locate(actuator)[2].height_limits_m

    # ------------------------------------------------------------------ homing
    def home(
        self,
        method: Literal["stall", "zero"] = "stall",
        *,
        position_m: float = 0.0,
        speed_m_s: float | None = None,
        timeout_s: float = 30.0,
    ) -> None:
        """Give every axis its position reference.

        ``"stall"``: sensorless homing, every axis drives down until its bottom end stop
        stalls it, takes that as hardware position 0 and backs off to its lower soft limit.
        ``"zero"``: declare every carriage's present position to be ``position_m`` (hardware
        frame), for carriages known to sit at a known height (for instance on the bottom
        stops after power-up).
        """
        home_boards(
            self.connections.values(),
            method,
            position_m=position_m,
            speed_m_s=speed_m_s,
            timeout_s=timeout_s,
            clock=self._clock,
        )

    # ------------------------------------------------------------------ commands
    def set_heights(self, heights: Mapping[int, float]) -> SetHeightsResult:
        """Send height targets (metres relative to rest) for some or all actuators."""
        per_board: dict[str, dict[int, float]] = {}
        for actuator, height in heights.items():
            conn, index, axis = self._locate(actuator)
            per_board.setdefault(conn.board_id, {})[index] = axis.position_of(float(height))
        applied: dict[int, float] = {}
        clamped: dict[int, tuple[float, float]] = {}

        def send(conn: BoardConnection) -> PendingRequest:
            pending, report = conn.submit_targets(per_board[conn.board_id])
            for index, sent in report.sent_m.items():
                axis = conn.config.axes[index]
                applied[axis.actuator] = axis.height_of(sent)
                if index in report.clamped:
                    clamped[axis.actuator] = (float(heights[axis.actuator]), applied[axis.actuator])
            return pending

        boards = [self.connections[b] for b in per_board]
        try:
            self._each(boards, send, lambda conn, pending: conn.collect(pending))
        except BoardRefusedError as exc:
            if exc.code == "FAULT":
                # an axis latched a fault since the last read (a stall can come between a
                # read and the next target): stop all and name the fault, not the refusal
                self.check_faults(self.read_states())
            raise
        return SetHeightsResult(applied_m=applied, clamped=clamped)

    def read_states(self) -> dict[int, ActuatorState]:
        """Every actuator's height, target, velocity and flags (no fault check)."""
        results = self._each(
            list(self.connections.values()),
            lambda conn: conn.submit_state(),
            lambda conn, pending: conn.collect_state(pending),
        )
        states: dict[int, ActuatorState] = {}
        for conn, axis_states in zip(self.connections.values(), results, strict=True):
            for s in axis_states:
                states[conn.config.axes[s.axis].actuator] = self._to_actuator(conn.config, s)
        return states

    def read_heights(self, *, check_faults: bool = True) -> dict[int, float]:
        """Every actuator's measured height; on a latched fault, stop all and raise."""
        states = self.read_states()
        if check_faults:
            self.check_faults(states)
        return {a: s.height_m for a, s in sorted(states.items())}

    def check_faults(self, states: Mapping[int, ActuatorState]) -> None:
        """Stop every board and raise if any actuator has a latched fault."""
        stalled = sorted(a for a, s in states.items() if s.stalled)
        lost = sorted(a for a, s in states.items() if s.encoder_fault)
        if not stalled and not lost:
            return
        report = self.stop_all()
        where = ", ".join(
            f"{a} (board {states[a].board_id} axis {states[a].axis})" for a in stalled or lost
        )
        tail = (
            "; every board was told to stop"
            + (f" (unreachable: {', '.join(report.unreachable)})" if report.unreachable else "")
            + "; fix the cause, then clear_faults() and enable_all()"
        )
        if stalled:
            raise StalledActuatorError(
                f"actuator(s) {where}: the encoder did not follow the command (stall){tail}",
                tuple(stalled),
            )
        raise EncoderFaultError(f"actuator(s) {where}: encoder not answering or no magnet{tail}")

    def stop_all(self) -> StopReport:
        """Tell every board to stop (hold position); never raises for a board that is gone."""
        pending: dict[str, PendingRequest] = {}
        unreachable: dict[str, str] = {}
        for conn in self.connections.values():
            try:
                pending[conn.board_id] = conn.submit_stop()
            except (HardwareError, SerialProtocolError) as exc:
                unreachable[conn.board_id] = str(exc)
        stopped = []
        for board_id, request in pending.items():
            try:
                self.connections[board_id].collect(request)
                stopped.append(board_id)
            except (HardwareError, SerialProtocolError) as exc:
                unreachable[board_id] = str(exc)
        return StopReport(stopped=tuple(stopped), unreachable=unreachable)

    def enable_all(self) -> None:
        for conn in self.connections.values():
            conn.enable()

    def disable_all(self) -> None:
        for conn in self.connections.values():
            conn.disable()

    def clear_faults(self, actuators: Iterable[int] | None = None) -> None:
        """Clear latched faults (all, or of some actuators); enable the axes afterwards."""
        if actuators is None:
            for conn in self.connections.values():
                conn.clear_faults()
            return
        for actuator in actuators:
            conn, index, _ = self._locate(actuator)
            conn.clear_faults(index)

    def health(self, *, query_firmware: bool = False) -> dict[str, BoardHealth]:
        """Per board: connected, counted errors, flags at the last read, the last error."""
        report: dict[str, BoardHealth] = {}
        for board_id, conn in self.connections.items():
            firmware: dict[str, int] | None = None
            if query_firmware and conn.connected:
                try:
                    firmware = conn.firmware_counters()
                except (HardwareError, SerialProtocolError) as exc:
                    conn.link.last_error = str(exc)
            flags = {
                conn.config.axes[index].actuator: flag_names(value)
                for index, value in conn.last_flags.items()
            }
            report[board_id] = BoardHealth(
                board_id=board_id,
                port=conn.port,
                connected=conn.connected,
                saw_ready=conn.link.saw_ready,
                counters=conn.link.counters.as_dict(),
                firmware_counters=firmware,
                flags=flags,
                last_error=conn.link.last_error,
            )
        return report

    # ------------------------------------------------------------------ helpers
    def _locate(self, actuator: int) -> tuple[BoardConnection, int, AxisConfig]:
        try:
            return self._where[actuator]
        except KeyError:
            raise BoardError(
                f"no board drives actuator {actuator!r}; configured actuators: "
                f"{', '.join(map(str, self.actuator_ids))}"
            ) from None

    @staticmethod
    def _to_actuator(board: BoardConfig, s: AxisState) -> ActuatorState:
        axis = board.axes[s.axis]
        return ActuatorState(
            actuator=axis.actuator,
            board_id=board.id,
            axis=s.axis,
            height_m=axis.height_of(s.position_m),
            target_m=axis.height_of(s.target_m),
            velocity_m_s=s.velocity_m_s,
            flags=s.flags,
        )

    def _each(
        self,
        boards: Sequence[BoardConnection],
        send: Callable[[BoardConnection], PendingRequest],
        receive: Callable[[BoardConnection, PendingRequest], T],
    ) -> list[T]:
        """Send to every board, then collect every reply; on a lost board stop the rest."""
        pending: list[tuple[BoardConnection, PendingRequest | None]] = []
        failure: Exception | None = None
        for conn in boards:
            try:
                pending.append((conn, send(conn)))
            except (HardwareError, SerialProtocolError) as exc:
                pending.append((conn, None))
                failure = failure or exc
        results: list[T] = []
        for conn, request in pending:
            if request is None:
                continue
            try:
                results.append(receive(conn, request))
            except (HardwareError, SerialProtocolError) as exc:
                failure = failure or exc
        if failure is not None:
            if isinstance(failure, BoardDisconnectedError):
                self.stop_all()  # the fabric is shared: the others must not carry on alone
            raise failure
        return results

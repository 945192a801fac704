"""One actuator board: open, identify, configure, command, read back.

:class:`BoardConnection` is the board's commands (``firmware/PROTOCOL.md``) on a
:class:`~mantagrid.drivers.link.BoardLink`, which carries the frames, the sequence
numbers, the retries and the counters (``connection.link``). The board's YAML
(:class:`~mantagrid.drivers.config.BoardConfig`) says which port, which axes and which
calibration.

Behaviour worth knowing:

- **Opening.** An Uno resets when its port opens; the connection waits up to
  ``timeouts.ready_s`` for the ``READY`` line (set ``resets_on_open: false`` for a board
  that does not reset), then sends ``ID`` and checks the board id and the number of axes
  against the YAML, then sends the watchdog time (``WDT``), each axis' calibration
  (``CAL``) and soft limits (``LIM``). :meth:`BoardConnection.start_open` and
  :meth:`BoardConnection.finish_open` split this so that a bus opens every port first.
- **Targets** are clamped into the axis' soft limits before they are sent (the firmware
  would refuse them); :meth:`BoardConnection.set_targets` reports which were clamped.
- **Errors** are the link's (:mod:`mantagrid.drivers.link`): a refusal raises
  :class:`~mantagrid.errors.BoardRefusedError`, a board gone
  :class:`~mantagrid.errors.BoardDisconnectedError` (until :meth:`~BoardConnection.open`
  or :meth:`~BoardConnection.reconnect`); a wrong board on the port or a configuration the
  board refuses leaves the connection closed.

Not thread-safe: use one connection from one thread.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Literal

from mantagrid.drivers.config import AxisConfig, BoardConfig, TimeoutConfig
from mantagrid.drivers.link import BoardLink, PendingRequest, TransportFactory, open_serial
from mantagrid.drivers.protocol import (
    FIRMWARE_MAJOR,
    LATCHED_FAULTS,
    AxisFlag,
    AxisStatus,
    Identity,
    Reply,
    metres_to_um,
    parse_counters,
    parse_identity,
    parse_state,
    um_to_metres,
)
from mantagrid.errors import BoardDisconnectedError, BoardError, SerialProtocolError


@dataclass(frozen=True)
class AxisState:
    """One axis as the board reports it, in metres (hardware frame)."""

    axis: int
    position_m: float
    target_m: float
    velocity_m_s: float
    flags: AxisFlag

    @classmethod
    def from_status(cls, status: AxisStatus) -> AxisState:
        return cls(
            axis=status.axis,
            position_m=um_to_metres(status.position_um),
            target_m=um_to_metres(status.target_um),
            velocity_m_s=um_to_metres(status.velocity_um_s),
            flags=status.flags,
        )

    @property
    def faulted(self) -> bool:
        return bool(self.flags & LATCHED_FAULTS)

    @property
    def homed(self) -> bool:
        return not self.flags & (AxisFlag.NOT_HOMED | AxisFlag.HOMING)


@dataclass(frozen=True)
class TargetReport:
    """What :meth:`BoardConnection.set_targets` sent (hardware frame, metres)."""

    requested_m: Mapping[int, float]
    sent_m: Mapping[int, float]
    clamped: tuple[int, ...] = ()
    """Axes whose target was outside the soft limits and was clamped."""


class BoardConnection:
    """One actuator board's commands on its link (see the module docstring)."""

    def __init__(
        self,
        config: BoardConfig,
        *,
        timeouts: TimeoutConfig | None = None,
        watchdog_s: float = 0.5,
        transport_factory: TransportFactory = open_serial,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.config = config
        self.timeouts = timeouts or TimeoutConfig()
        self.watchdog_s = watchdog_s
        self._clock = clock
        self._sleep = sleep
        self.link = BoardLink(
            config.id,
            config.port,
            config.baud,
            timeouts=self.timeouts,
            transport_factory=transport_factory,
            clock=clock,
        )
        """The serial link: requests, retries, counters, READY lines, the last error."""
        self.identity: Identity | None = None
        self.last_flags: dict[int, AxisFlag] = {}

    # ------------------------------------------------------------------ identity
    @property
    def board_id(self) -> str:
        return self.config.id

    @property
    def port(self) -> str:
        return self.config.port

    @property
    def connected(self) -> bool:
        """The link is open (and has not been lost)."""
        return self.link.connected

    def __repr__(self) -> str:
        state = "connected" if self.connected else "disconnected"
        return f"BoardConnection({self.board_id!r}, {self.port!r}, {state})"

    # ------------------------------------------------------------------ open / close
    def open(self) -> None:
        """Open the port, wait for READY, identify and configure the board."""
        self.start_open()
        self.finish_open()

    def start_open(self) -> None:
        """Open the port only (a bus opens every port first, so the boards boot together)."""
        self.link.open()

    def finish_open(self) -> None:
        """Wait for READY (if the board resets on open), then identify and configure it."""
        link = self.link
        if not link.connected:
            raise BoardDisconnectedError(f"board {self.board_id}: start_open() first")
        try:
            if self.config.resets_on_open:
                # no READY: the ID that follows tells whether the board is there
                link.wait_ready(link.opened_at + self.timeouts.ready_s)
            else:
                # End any half line a previous session left in the board (empty lines are
                # ignored), so the first request is not appended to it.
                link.write_raw(b"\n", count=False)
            self.identity = self.identify()
            self._check_identity(self.identity)
            self._configure()
        except BoardDisconnectedError as exc:
            if not link.saw_ready and self.config.resets_on_open:
                raise BoardDisconnectedError(
                    f"board {self.board_id} on {self.port}: no READY line within "
                    f"{self.timeouts.ready_s:g} s and no answer to ID ({exc})"
                ) from exc
            raise
        except Exception:
            self.close()  # a wrong board, a refused setting, a garbled reply: leave it closed
            raise

    def _configure(self) -> None:
        """Send the watchdog time and every axis' calibration and soft limits."""
        self.link.request("WDT", max(50, round(self.watchdog_s * 1000)))
        for index, axis in sorted(self.config.axes.items()):
            self.link.request("CAL", index, metres_to_um(axis.metres_per_rev), axis.direction)
            lower, upper = self._limits_um(axis)
            self.link.request("LIM", index, lower, upper)

    def close(self) -> None:
        """Close the port (a board keeps its last targets until its watchdog stops it)."""
        self.link.close()

    def reconnect(self, settle_s: float = 0.1) -> None:
        """Close, wait ``settle_s`` for the port to settle, open again.

        An Uno resets when its port opens: its axes must be homed again afterwards.
        """
        self.link.counters.reconnects += 1
        self.close()
        self._sleep(settle_s)
        self.open()

    def __enter__(self) -> BoardConnection:
        if not self.connected:
            self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_identity(self, identity: Identity) -> None:
        expected_axes = len(self.config.axes)
        if identity.board_id != self.config.id:
            raise BoardError(
                f"the board on {self.port} says it is {identity.board_id!r}; the hardware "
                f"config expects {self.config.id!r} there (check the cabling or the YAML)"
            )
        if identity.axes != expected_axes:
            raise BoardError(
                f"board {self.board_id} on {self.port} has {identity.axes} axes; the hardware "
                f"config gives it {expected_axes}"
            )
        if identity.firmware_major != FIRMWARE_MAJOR:
            raise BoardError(
                f"board {self.board_id} runs firmware {identity.firmware}; this driver speaks "
                f"to firmware {FIRMWARE_MAJOR}.x"
            )

    # ------------------------------------------------------------------ commands
    def collect(self, pending: PendingRequest) -> Reply:
        """The reply to a request submitted with one of the ``submit_*`` methods."""
        return self.link.collect(pending)

    def identify(self) -> Identity:
        """Ask the board who it is (``ID``)."""
        return parse_identity(self.link.request("ID"))

    def submit_targets(self, targets_m: Mapping[int, float]) -> tuple[PendingRequest, TargetReport]:
        """Clamp ``{axis: hardware position in m}`` into the soft limits and send ``TGT``."""
        args: list[int | str] = []
        sent: dict[int, float] = {}
        clamped: list[int] = []
        for index, value in sorted(targets_m.items()):
            axis = self._axis(index)
            if not math.isfinite(value):
                raise BoardError(
                    f"target {value!r} for board {self.board_id} axis {index} is not finite"
                )
            lower, upper = self._limits_um(axis)
            um = metres_to_um(value)
            if um < lower or um > upper:
                clamped.append(index)
                um = min(max(um, lower), upper)
            args += [index, um]
            sent[index] = um_to_metres(um)
        if not args:
            raise BoardError(f"no targets given for board {self.board_id}")
        self.link.counters.clamped_targets += len(clamped)
        report = TargetReport(requested_m=dict(targets_m), sent_m=sent, clamped=tuple(clamped))
        return self.link.submit("TGT", *args), report

    def set_targets(self, targets_m: Mapping[int, float]) -> TargetReport:
        """Send hardware-frame targets (metres), clamped into the soft limits."""
        pending, report = self.submit_targets(targets_m)
        self.collect(pending)
        return report

    def submit_state(self) -> PendingRequest:
        return self.link.submit("ST")

    def collect_state(self, pending: PendingRequest) -> tuple[AxisState, ...]:
        states = tuple(AxisState.from_status(s) for s in parse_state(self.collect(pending)))
        if sorted(s.axis for s in states) != sorted(self.config.axes):
            raise SerialProtocolError(
                f"board {self.board_id} reported axes {[s.axis for s in states]}, "
                f"expected {sorted(self.config.axes)}"
            )
        self.last_flags = {s.axis: s.flags for s in states}
        return states

    def read_state(self) -> tuple[AxisState, ...]:
        """Position, target, velocity and flags of every axis (``ST``)."""
        return self.collect_state(self.submit_state())

    def submit_stop(self) -> PendingRequest:
        """Send ``STOP`` for every axis without waiting (a bus stops every board at once)."""
        return self.link.submit("STOP", retry=True)

    def zero(self, axis: int, position_m: float = 0.0) -> None:
        """Declare the carriage's present position to be ``position_m`` (``ZERO``)."""
        self._axis(axis)
        self.link.request("ZERO", axis, metres_to_um(position_m))

    def home(self, axis: int, speed_m_s: float | None = None) -> None:
        """Start sensorless homing: down until the end stop stalls the motor (``HOME``)."""
        self._axis(axis)
        args: tuple[int | str, ...] = (axis,)
        if speed_m_s is not None:
            args += (metres_to_um(speed_m_s),)
        self.link.request("HOME", *args)

    def wait_homed(self, timeout_s: float, poll_s: float = 0.05) -> None:
        """Poll until no axis is homing or unhomed; raise on a fault or at the timeout."""
        deadline = self._clock() + timeout_s
        while True:
            states = self.read_state()
            faulted = [s.axis for s in states if s.faulted]
            if faulted:
                raise BoardError(
                    f"board {self.board_id}: axis {faulted} faulted while homing "
                    f"({self.last_flags})"
                )
            if all(s.homed for s in states):
                return
            if self._clock() >= deadline:
                raise BoardError(
                    f"board {self.board_id}: homing did not finish within {timeout_s:g} s"
                )
            self._sleep(poll_s)

    def enable(self, axis: int | None = None) -> None:
        self._axis_command("EN", axis)

    def disable(self, axis: int | None = None) -> None:
        self._axis_command("DIS", axis)

    def stop(self, axis: int | None = None) -> None:
        """Controlled stop: every (or one) axis holds at its nearest reachable point."""
        self._axis_command("STOP", axis)

    def clear_faults(self, axis: int | None = None) -> None:
        """Clear latched faults (the axis stays disabled: :meth:`enable` it after)."""
        self._axis_command("CLR", axis)

    def set_watchdog(self, seconds: float) -> None:
        self.link.request("WDT", round(seconds * 1000))
        self.watchdog_s = seconds

    def firmware_counters(self) -> dict[str, int]:
        """The board's own error counters (``ERRS``): cks, mal, unk, ovf, ref, wdt."""
        return parse_counters(self.link.request("ERRS"))

    def _axis_command(self, command: str, axis: int | None) -> None:
        if axis is None:
            self.link.request(command)
        else:
            self._axis(axis)
            self.link.request(command, axis)

    def _axis(self, index: int) -> AxisConfig:
        try:
            return self.config.axes[index]
        except KeyError:
            raise BoardError(
                f"board {self.board_id} has no axis {index}; axes: {sorted(self.config.axes)}"
            ) from None

    @staticmethod
    def _limits_um(axis: AxisConfig) -> tuple[int, int]:
        lower, upper = axis.soft_limits_m
        return math.ceil(lower * 1e6 - 1e-6), math.floor(upper * 1e6 + 1e-6)


def home_boards(
    connections: Iterable[BoardConnection],
    method: Literal["stall", "zero"],
    *,
    position_m: float = 0.0,
    speed_m_s: float | None = None,
    timeout_s: float = 30.0,
    clock: Callable[[], float] = time.monotonic,
) -> None:
    """Give every axis of these boards its position reference, all boards at once.

    ``"stall"``: start sensorless homing on every axis (``HOME``, at ``speed_m_s`` or the
    firmware's default), then wait for all of them against one deadline ``timeout_s`` away
    on ``clock``. ``"zero"``: declare every carriage to be at hardware ``position_m``.
    """
    boards = list(connections)
    for conn in boards:
        for index in sorted(conn.config.axes):
            if method == "zero":
                conn.zero(index, position_m)
            else:
                conn.home(index, speed_m_s)
    if method == "stall":
        deadline = clock() + timeout_s
        for conn in boards:
            conn.wait_homed(max(0.0, deadline - clock()))

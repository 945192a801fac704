"""One actuator board over a serial line: open, identify, configure, command, read back.

:class:`BoardConnection` speaks the protocol of ``firmware/PROTOCOL.md`` through any
serial-like transport. It never opens a port by itself: a ``transport_factory`` (by default
:func:`open_serial`, which calls ``serial.serial_for_url`` and so accepts a device path, a
pty path or ``socket://host:port``) is called with ``(url, baudrate, poll_timeout_s)``, and
tests may pass their own.

Behaviour worth knowing:

- **Opening.** An Uno resets when its port opens; the connection waits up to
  ``timeouts.ready_s`` for the ``READY`` line (set ``resets_on_open: false`` for a board
  that does not reset), then sends ``ID`` and checks the board id and the number of axes
  against the YAML, then sends the watchdog time (``WDT``), each axis' calibration
  (``CAL``) and soft limits (``LIM``).
- **Requests.** One request is in flight per board at a time; :meth:`submit` and
  :meth:`collect` split it so that a bus can have every board working at once. A reply that
  does not come within ``timeouts.reply_s`` is asked for again with a new sequence number
  (``timeouts.retries`` times); replies with another sequence number (late answers to an
  earlier attempt) are dropped and counted. A request the board reports as damaged
  (``ERR CHECKSUM``/``MALFORMED``/``OVERFLOW``) is sent again too.
- **Targets** are clamped into the axis' soft limits before they are sent (the firmware
  would refuse them); :meth:`set_targets` reports which were clamped.
- **Errors.** An ``ERR`` reply raises :class:`~mantagrid.errors.BoardRefusedError`; a port
  that fails or a board that stays silent through all retries raises
  :class:`~mantagrid.errors.BoardDisconnectedError` and marks the connection disconnected
  (every later call raises it too, until :meth:`reconnect`).

Not thread-safe: use one connection from one thread.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Protocol

from mantagrid.drivers.config import AxisConfig, BoardConfig, TimeoutConfig
from mantagrid.drivers.protocol import (
    FIRMWARE_MAJOR,
    FRAME_ERROR_CODES,
    LATCHED_FAULTS,
    AxisFlag,
    AxisStatus,
    Identity,
    ReadyLine,
    Reply,
    encode_request,
    metres_to_um,
    next_seq,
    parse_counters,
    parse_identity,
    parse_line,
    parse_state,
    um_to_metres,
)
from mantagrid.errors import (
    BoardDisconnectedError,
    BoardError,
    BoardRefusedError,
    FrameChecksumError,
    SerialProtocolError,
    require_extra,
)

POLL_TIMEOUT_S = 0.01
"""Read timeout given to the transport: how long one read may block while waiting."""

MAX_LINE_BYTES = 512
"""A longer line from a board is noise (the firmware's replies are at most 160 bytes)."""


class SerialTransport(Protocol):
    """What the connection needs from a pyserial ``Serial`` (or a test double)."""

    timeout: float | None

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes, /) -> int | None: ...

    @property
    def in_waiting(self) -> int: ...

    def reset_input_buffer(self) -> None: ...

    def close(self) -> None: ...


TransportFactory = Callable[[str, int, float], SerialTransport]
"""``factory(url, baudrate, timeout_s)`` -> an open transport."""


def open_serial(url: str, baudrate: int, timeout: float) -> SerialTransport:
    """Open ``url`` (device path, pty path or pyserial URL such as ``socket://h:p``)."""
    require_extra("serial", "hardware")
    import serial

    try:
        transport: SerialTransport = serial.serial_for_url(
            url, baudrate=baudrate, timeout=timeout, write_timeout=1.0, exclusive=True
        )
    except (OSError, ValueError) as exc:  # serial.SerialException is an OSError
        raise BoardDisconnectedError(f"cannot open {url}: {exc}") from exc
    return transport


@dataclass
class LinkCounters:
    """What went wrong on one board's link, counted by the driver."""

    requests: int = 0
    """Frames sent (retries included)."""
    replies: int = 0
    """Valid replies received."""
    checksum_errors: int = 0
    """Lines from the board whose checksum did not match."""
    malformed_replies: int = 0
    """Lines from the board that were not valid frames (other than checksum errors)."""
    sequence_errors: int = 0
    """Replies with another sequence number than the one awaited (late or stray)."""
    timeouts: int = 0
    """Replies that did not come in time."""
    retries: int = 0
    """Requests sent again (after a timeout or a damaged-request error)."""
    damaged_requests: int = 0
    """Requests the board reported as damaged (ERR CHECKSUM, MALFORMED, OVERFLOW)."""
    refused: int = 0
    """Requests the board refused (other ERR replies)."""
    clamped_targets: int = 0
    """Targets clamped into the soft limits before sending."""
    resets: int = 0
    """READY lines seen (each is a board reset)."""
    reconnects: int = 0

    def as_dict(self) -> dict[str, int]:
        return asdict(self)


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


@dataclass
class PendingRequest:
    """A request in flight (see :meth:`BoardConnection.submit`)."""

    command: str
    args: tuple[int | str, ...]
    seq: int
    deadline: float
    attempts: int = 1
    retry: bool = True


@dataclass
class _LineReader:
    """Assembles lines from a transport, with deadlines."""

    buffer: bytearray = field(default_factory=bytearray)

    def read_line(
        self, transport: SerialTransport, deadline: float, clock: Callable[[], float]
    ) -> bytes | None:
        while True:
            newline = self.buffer.find(b"\n")
            if newline >= 0:
                line = bytes(self.buffer[: newline + 1])
                del self.buffer[: newline + 1]
                return line
            if len(self.buffer) > MAX_LINE_BYTES:
                line = bytes(self.buffer)
                self.buffer.clear()
                return line  # noise: parsing it fails and counts it
            # bytes that have already arrived are taken before the deadline is checked, so
            # one slow board does not make the boards read after it time out too
            waiting = transport.in_waiting
            if waiting > 0:
                self.buffer.extend(transport.read(waiting))
                continue
            if clock() >= deadline:
                return None
            chunk = transport.read(1)
            if chunk:
                self.buffer.extend(chunk)


class BoardConnection:
    """The link to one actuator board (see the module docstring)."""

    def __init__(
        self,
        config: BoardConfig,
        *,
        timeouts: TimeoutConfig | None = None,
        watchdog_s: float = 0.5,
        transport_factory: TransportFactory = open_serial,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.config = config
        self.timeouts = timeouts or TimeoutConfig()
        self.watchdog_s = watchdog_s
        self._factory = transport_factory
        self._clock = clock
        self._transport: SerialTransport | None = None
        self._reader = _LineReader()
        self._seq = 0
        self._opened_at = 0.0
        self._pending: PendingRequest | None = None
        self.connected = False
        self.saw_ready = False
        self.identity: Identity | None = None
        self.counters = LinkCounters()
        self.last_error: str | None = None
        self.last_flags: dict[int, AxisFlag] = {}

    # ------------------------------------------------------------------ identity
    @property
    def board_id(self) -> str:
        return self.config.id

    @property
    def port(self) -> str:
        return self.config.port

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
        self.close()
        self._reader = _LineReader()
        transport = self._factory(self.config.port, self.config.baud, POLL_TIMEOUT_S)
        transport.timeout = POLL_TIMEOUT_S
        self._transport = transport
        self._opened_at = self._clock()
        self.saw_ready = False
        self.connected = True
        self.last_error = None

    def finish_open(self) -> None:
        """Wait for READY (if the board resets on open), then identify and configure it."""
        if self._transport is None:
            raise BoardDisconnectedError(f"board {self.board_id}: start_open() first")
        try:
            if self.config.resets_on_open:
                self._wait_ready(self._opened_at + self.timeouts.ready_s)
            else:
                # End any half line a previous session left in the board (empty lines are
                # ignored), so the first request is not appended to it.
                self._write(self._require_transport(), b"\n", count=False)
            self.identity = self.identify()
            self._check_identity(self.identity)
            self.request("WDT", max(50, round(self.watchdog_s * 1000)))
            for index, axis in sorted(self.config.axes.items()):
                self.request("CAL", index, metres_to_um(axis.metres_per_rev), axis.direction)
                lower, upper = self._limits_um(axis)
                self.request("LIM", index, lower, upper)
        except BoardDisconnectedError as exc:
            if not self.saw_ready and self.config.resets_on_open:
                raise BoardDisconnectedError(
                    f"board {self.board_id} on {self.port}: no READY line within "
                    f"{self.timeouts.ready_s:g} s and no answer to ID ({exc})"
                ) from exc
            raise
        except Exception:
            self.close()  # a wrong board, a refused setting, a garbled reply: leave it closed
            raise

    def close(self) -> None:
        """Close the port (a board keeps its last targets until its watchdog stops it)."""
        transport, self._transport = self._transport, None
        self.connected = False
        self._pending = None
        if transport is not None:
            with contextlib.suppress(OSError):
                transport.close()

    def reconnect(self, settle_s: float = 0.1) -> None:
        """Close, wait ``settle_s`` for the port to settle, open again.

        An Uno resets when its port opens: its axes must be homed again afterwards.
        """
        self.counters.reconnects += 1
        self.close()
        time.sleep(settle_s)
        self.open()

    def __enter__(self) -> BoardConnection:
        if not self.connected:
            self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _wait_ready(self, deadline: float) -> None:
        while True:
            line = self._read_line(deadline)
            if line is None:
                return  # no READY: the ID that follows tells whether the board is there
            try:
                parsed = parse_line(line)
            except FrameChecksumError:
                self.counters.checksum_errors += 1
                continue
            except SerialProtocolError:
                self.counters.malformed_replies += 1  # boot noise
                continue
            if isinstance(parsed, ReadyLine):
                self.saw_ready = True
                self.counters.resets += 1
                return
            self.counters.sequence_errors += 1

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

    # ------------------------------------------------------------------ requests
    def submit(self, command: str, *args: int | str, retry: bool = True) -> PendingRequest:
        """Send a request without waiting; :meth:`collect` gets its reply."""
        transport = self._require_transport()
        if self._pending is not None:
            raise BoardError(
                f"board {self.board_id}: {self._pending.command} is still in flight; "
                "collect() it before submitting another request"
            )
        self._seq = next_seq(self._seq)
        frame = encode_request(self._seq, command, *args)
        self._write(transport, frame)
        pending = PendingRequest(
            command=command,
            args=args,
            seq=self._seq,
            deadline=self._clock() + self.timeouts.reply_s,
            retry=retry,
        )
        self._pending = pending
        return pending

    def collect(self, pending: PendingRequest) -> Reply:
        """Wait for the reply to ``pending`` (retrying as configured); raise on ERR."""
        if pending is not self._pending:
            raise BoardError(f"board {self.board_id}: that request is not in flight")
        try:
            return self._collect(pending)
        finally:
            self._pending = None

    def request(self, command: str, *args: int | str) -> Reply:
        """Send one request and wait for its OK reply."""
        return self.collect(self.submit(command, *args))

    def _collect(self, pending: PendingRequest) -> Reply:
        max_attempts = 1 + (self.timeouts.retries if pending.retry else 0)
        while True:
            reply = self._await_reply(pending)
            if reply is not None and reply.ok:
                return reply
            if reply is not None and reply.code not in FRAME_ERROR_CODES:
                self.counters.refused += 1
                raise BoardRefusedError(
                    f"board {self.board_id} refused {pending.command} "
                    f"{' '.join(map(str, pending.args))}: {reply.code}"
                    + (f" (axis {reply.error_axis})" if reply.error_axis is not None else "")
                    + _explain(reply.code),
                    code=reply.code or "",
                    axis=reply.error_axis,
                )
            if reply is None:
                self.counters.timeouts += 1
            else:
                self.counters.damaged_requests += 1
            if pending.attempts >= max_attempts:
                if reply is not None:
                    raise SerialProtocolError(
                        f"board {self.board_id}: {pending.command} arrived damaged "
                        f"{pending.attempts} times ({reply.code})"
                    )
                message = (
                    f"board {self.board_id} on {self.port} did not answer {pending.command} "
                    f"within {self.timeouts.reply_s:g} s ({pending.attempts} attempts)"
                )
                self._lost(message)
                raise BoardDisconnectedError(message)
            # Again, with a new sequence number: a late reply to the old one is dropped.
            self.counters.retries += 1
            transport = self._require_transport()
            self._seq = next_seq(self._seq)
            pending.seq = self._seq
            pending.attempts += 1
            pending.deadline = self._clock() + self.timeouts.reply_s
            self._write(transport, encode_request(pending.seq, pending.command, *pending.args))

    def _await_reply(self, pending: PendingRequest) -> Reply | None:
        while True:
            line = self._read_line(pending.deadline)
            if line is None:
                return None
            try:
                parsed = parse_line(line)
            except FrameChecksumError:
                self.counters.checksum_errors += 1
                continue
            except SerialProtocolError:
                self.counters.malformed_replies += 1
                continue
            if isinstance(parsed, ReadyLine):
                # The board reset under us: whatever we asked is lost, and so is its homing.
                self.counters.resets += 1
                self.saw_ready = True
                self.last_error = f"board {self.board_id} reset unexpectedly"
                continue
            if parsed.seq == pending.seq:
                self.counters.replies += 1
                return parsed
            if parsed.seq is None and not parsed.ok and parsed.code in FRAME_ERROR_CODES:
                # The board could not read the sequence number: it can only be ours.
                self.counters.replies += 1
                return parsed
            self.counters.sequence_errors += 1

    def _require_transport(self) -> SerialTransport:
        if self._transport is None or not self.connected:
            raise BoardDisconnectedError(
                f"board {self.board_id} on {self.port} is not connected"
                + (f" ({self.last_error})" if self.last_error else "")
            )
        return self._transport

    def _write(self, transport: SerialTransport, frame: bytes, count: bool = True) -> None:
        try:
            transport.write(frame)
        except (OSError, ValueError) as exc:
            message = f"board {self.board_id} on {self.port}: write failed ({exc})"
            self._lost(message)
            raise BoardDisconnectedError(message) from exc
        if count:
            self.counters.requests += 1

    def _read_line(self, deadline: float) -> bytes | None:
        transport = self._require_transport()
        try:
            return self._reader.read_line(transport, deadline, self._clock)
        except (OSError, ValueError, TypeError) as exc:
            # pyserial raises SerialException (an OSError) when the port disappears; a
            # closed port raises ValueError/TypeError inside pyserial.
            message = f"board {self.board_id} on {self.port}: port lost ({exc})"
            self._lost(message)
            raise BoardDisconnectedError(message) from exc

    def _lost(self, message: str) -> None:
        self.last_error = message
        self.close()

    def write_raw(self, data: bytes) -> None:
        """Send bytes as they are (diagnostics and tests: a deliberately corrupted frame)."""
        self._write(self._require_transport(), data)

    def read_reply_raw(self, timeout_s: float) -> Reply | ReadyLine | None:
        """Read and parse the next line within ``timeout_s`` (diagnostics and tests)."""
        line = self._read_line(self._clock() + timeout_s)
        return None if line is None else parse_line(line)

    # ------------------------------------------------------------------ commands
    def identify(self) -> Identity:
        """Ask the board who it is (``ID``)."""
        return parse_identity(self.request("ID"))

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
        self.counters.clamped_targets += len(clamped)
        report = TargetReport(requested_m=dict(targets_m), sent_m=sent, clamped=tuple(clamped))
        return self.submit("TGT", *args), report

    def set_targets(self, targets_m: Mapping[int, float]) -> TargetReport:
        """Send hardware-frame targets (metres), clamped into the soft limits."""
        pending, report = self.submit_targets(targets_m)
        self.collect(pending)
        return report

    def submit_state(self) -> PendingRequest:
        return self.submit("ST")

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

    def zero(self, axis: int, position_m: float = 0.0) -> None:
        """Declare the carriage's present position to be ``position_m`` (``ZERO``)."""
        self._axis(axis)
        self.request("ZERO", axis, metres_to_um(position_m))

    def home(self, axis: int, speed_m_s: float | None = None) -> None:
        """Start sensorless homing: down until the end stop stalls the motor (``HOME``)."""
        self._axis(axis)
        args: tuple[int | str, ...] = (axis,)
        if speed_m_s is not None:
            args += (metres_to_um(speed_m_s),)
        self.request("HOME", *args)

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
            time.sleep(poll_s)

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
        self.request("WDT", round(seconds * 1000))
        self.watchdog_s = seconds

    def firmware_counters(self) -> dict[str, int]:
        """The board's own error counters (``ERRS``): cks, mal, unk, ovf, ref, wdt."""
        return parse_counters(self.request("ERRS"))

    def _axis_command(self, command: str, axis: int | None) -> None:
        if axis is None:
            self.request(command)
        else:
            self._axis(axis)
            self.request(command, axis)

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


_EXPLANATIONS = {
    "NOTHOMED": "; home the axis (HOME) or declare its position (ZERO) first",
    "FAULT": "; clear the fault (CLR) and enable the axis (EN) once the cause is fixed",
    "DISABLED": "; enable the axis (EN) first",
    "LIMIT": "; the value is outside the soft limits",
    "BUSY": "; the axis is homing",
}


def _explain(code: str | None) -> str:
    return _EXPLANATIONS.get(code or "", "")

"""The serial link to one board: transport, lines with deadlines, sequence numbers, retries.

:class:`BoardLink` carries the frames of ``firmware/PROTOCOL.md`` (built and parsed by
:mod:`mantagrid.drivers.protocol`) over any serial-like transport, and knows no board
command: :mod:`mantagrid.drivers.board` speaks to the board through it. It never opens a
port by itself: a ``transport_factory`` (by default :func:`open_serial`, which calls
``serial.serial_for_url`` and so accepts a device path, a pty path or
``socket://host:port``) is called with ``(url, baudrate, poll_timeout_s)``, and tests may
pass their own.

- **Requests.** One request is in flight at a time; :meth:`BoardLink.submit` and
  :meth:`BoardLink.collect` split it so that a bus can have every board working at once.
  A reply that does not come within ``timeouts.reply_s`` (on the link's ``clock``) is
  asked for again with a new sequence number (``timeouts.retries`` times); replies with
  another sequence number (late answers to an earlier attempt) are dropped and counted. A
  request the board reports as damaged (``ERR CHECKSUM``/``MALFORMED``/``OVERFLOW``) is
  sent again too.
- **Errors.** Any other ``ERR`` reply raises :class:`~mantagrid.errors.BoardRefusedError`;
  a port that fails or a board that stays silent through all retries raises
  :class:`~mantagrid.errors.BoardDisconnectedError` and closes the link (every later call
  raises it too, until :meth:`BoardLink.open`).
- **Counters.** :class:`LinkCounters` counts every damaged, stray or late frame, retry,
  refusal and board reset (a ``READY`` line).

Not thread-safe: use one link from one thread.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Protocol

from mantagrid.drivers.config import TimeoutConfig
from mantagrid.drivers.protocol import (
    FRAME_ERROR_CODES,
    ReadyLine,
    Reply,
    encode_request,
    explain_error,
    next_seq,
    parse_line,
)
from mantagrid.errors import (
    BoardDisconnectedError,
    BoardError,
    BoardRefusedError,
    FrameChecksumError,
    HardwareError,
    SerialProtocolError,
    require_extra,
)

POLL_TIMEOUT_S = 0.01
"""Read timeout given to the transport: how long one read may block while waiting."""

MAX_LINE_BYTES = 512
"""A longer line from a board is noise (the firmware's replies are at most 160 bytes)."""


class SerialTransport(Protocol):
    """What the link needs from a pyserial ``Serial`` (or a test double)."""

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


@dataclass
class PendingRequest:
    """A request in flight (see :meth:`BoardLink.submit`)."""

    command: str
    args: tuple[int | str, ...]
    seq: int
    deadline: float
    attempts: int = 1
    retry: bool = True


@dataclass
class LineReader:
    """Assembles lines from a transport, with deadlines."""

    buffer: bytearray = field(default_factory=bytearray)

    def read_line(
        self, transport: SerialTransport, deadline: float, clock: Callable[[], float]
    ) -> bytes | None:
        """The next line (with its ``\\n``), or None once ``clock()`` reaches ``deadline``."""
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


class BoardLink:
    """The framed, retrying serial link to one board (see the module docstring).

    ``board_id`` and ``port`` name the board in messages; ``baud`` is given to the factory.
    """

    def __init__(
        self,
        board_id: str,
        port: str,
        baud: int,
        *,
        timeouts: TimeoutConfig | None = None,
        transport_factory: TransportFactory = open_serial,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.board_id = board_id
        self.port = port
        self.baud = baud
        self.timeouts = timeouts or TimeoutConfig()
        self._factory = transport_factory
        self._clock = clock
        self._transport: SerialTransport | None = None
        self._reader = LineReader()
        self._seq = 0
        self._pending: PendingRequest | None = None
        self.opened_at = 0.0
        """When the port was last opened (the link's clock)."""
        self.connected = False
        self.saw_ready = False
        """A READY line (a board reset) was seen since the port was opened."""
        self.counters = LinkCounters()
        self.last_error: str | None = None

    def __repr__(self) -> str:
        state = "connected" if self.connected else "disconnected"
        return f"BoardLink({self.board_id!r}, {self.port!r}, {state})"

    # ------------------------------------------------------------------ open / close
    def open(self) -> None:
        """Open the port (closing it first if open); nothing is sent or awaited."""
        self.close()
        self._reader = LineReader()
        transport = self._factory(self.port, self.baud, POLL_TIMEOUT_S)
        transport.timeout = POLL_TIMEOUT_S
        self._transport = transport
        self.opened_at = self._clock()
        self.saw_ready = False
        self.connected = True
        self.last_error = None

    def close(self) -> None:
        """Close the port (idempotent); a request in flight is forgotten."""
        transport, self._transport = self._transport, None
        self.connected = False
        self._pending = None
        if transport is not None:
            with contextlib.suppress(OSError):
                transport.close()

    def wait_ready(self, deadline: float) -> bool:
        """Read until a ``READY`` line or ``deadline``; True if one came (a board reset)."""
        while True:
            parsed = self._next_frame(deadline)  # boot noise is counted and skipped
            if parsed is None:
                return False
            if isinstance(parsed, ReadyLine):
                self.saw_ready = True
                self.counters.resets += 1
                return True
            self.counters.sequence_errors += 1

    # ------------------------------------------------------------------ requests
    @property
    def in_flight(self) -> PendingRequest | None:
        """The request submitted and not collected yet, if any."""
        return self._pending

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

    def abandon(self) -> None:
        """Finish a request an interrupted exchange left in flight, ignoring its outcome.

        Afterwards a new request can be submitted (for instance ``STOP``). Link and board
        errors are swallowed: the link may be the reason the exchange was interrupted.
        """
        pending = self._pending
        if pending is not None and self.connected:
            with contextlib.suppress(HardwareError, SerialProtocolError):
                self.collect(pending)

    def _collect(self, pending: PendingRequest) -> Reply:
        max_attempts = 1 + (self.timeouts.retries if pending.retry else 0)
        while True:
            reply = self._await_reply(pending)
            if reply is not None and reply.ok:
                return reply
            if reply is not None and reply.code not in FRAME_ERROR_CODES:
                self.counters.refused += 1
                raise self._refused(pending, reply)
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

    def _refused(self, pending: PendingRequest, reply: Reply) -> BoardRefusedError:
        axis = reply.error_axis
        return BoardRefusedError(
            f"board {self.board_id} refused {pending.command} "
            f"{' '.join(map(str, pending.args))}: {reply.code}"
            + (f" (axis {axis})" if axis is not None else "")
            + explain_error(reply.code),
            code=reply.code or "",
            axis=axis,
        )

    def _await_reply(self, pending: PendingRequest) -> Reply | None:
        while True:
            parsed = self._next_frame(pending.deadline)
            if parsed is None:
                return None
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

    def _next_frame(self, deadline: float) -> Reply | ReadyLine | None:
        """The next line that parses, or None at ``deadline``; damaged lines are counted."""
        while True:
            line = self._read_line(deadline)
            if line is None:
                return None
            try:
                return parse_line(line)
            except FrameChecksumError:
                self.counters.checksum_errors += 1
            except SerialProtocolError:
                self.counters.malformed_replies += 1

    # ------------------------------------------------------------------ raw access
    def write_raw(self, data: bytes, *, count: bool = True) -> None:
        """Send bytes as they are (a line end, or a deliberately corrupted frame in tests).

        ``count``: count it in :attr:`LinkCounters.requests`.
        """
        self._write(self._require_transport(), data, count=count)

    def read_reply_raw(self, timeout_s: float) -> Reply | ReadyLine | None:
        """Read and parse the next line within ``timeout_s`` (diagnostics and tests)."""
        line = self._read_line(self._clock() + timeout_s)
        return None if line is None else parse_line(line)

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

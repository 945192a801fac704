"""Frames of the actuator-board serial protocol, in pure Python (no serial port here).

The protocol is documented in ``firmware/PROTOCOL.md``; in short, every line is printable
ASCII ending in ``\\n``::

    <seq> <CMD> <args...> *<CC>          host -> board
    <seq> OK <CMD> <fields...> *<CC>     board -> host, success
    <seq> ERR <CODE> [<axis>] *<CC>      board -> host, refusal ("-" when the seq was unreadable)
    READY id=<board> fw=<version> axes=<n> *<CC>   board -> host, after every reset

``CC`` is the CRC-8/SMBUS (polynomial 0x07, initial value 0) of every byte before the ``*``
(so including the space in front of it), as two hex digits. Sequence numbers are 0..65535
and wrap; positions are integer micrometres, velocities micrometres per second.

Everything that cannot be parsed raises :class:`~mantagrid.errors.SerialProtocolError`
(:class:`~mantagrid.errors.FrameChecksumError` for a checksum mismatch), never anything else.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from mantagrid.errors import FrameChecksumError, SerialProtocolError

MAX_SEQ = 65535
"""Sequence numbers run 0..MAX_SEQ and then wrap to 0."""

MAX_REQUEST_LINE = 96
"""The firmware's longest request line, in bytes without the line end."""

MAX_ARGS = 8
"""The most arguments a request may carry after its command name."""

FIRMWARE_MAJOR = 1
"""The firmware major version this driver speaks to."""

ERROR_CODES = frozenset(
    {
        "CHECKSUM",
        "MALFORMED",
        "UNKNOWN",
        "ARGS",
        "AXIS",
        "LIMIT",
        "FAULT",
        "DISABLED",
        "NOTHOMED",
        "BUSY",
        "OVERFLOW",
        "STORAGE",
    }
)
"""Error codes an ``ERR`` reply can carry (see PROTOCOL.md for their meaning)."""

FRAME_ERROR_CODES = frozenset({"CHECKSUM", "MALFORMED", "OVERFLOW"})
"""Codes meaning the request arrived damaged (worth sending again), not that it was refused."""

ERROR_HINTS = {
    "NOTHOMED": "; home the axis (HOME) or declare its position (ZERO) first",
    "FAULT": "; clear the fault (CLR) and enable the axis (EN) once the cause is fixed",
    "DISABLED": "; enable the axis (EN) first",
    "LIMIT": "; the value is outside the soft limits",
    "BUSY": "; the axis is homing",
}
"""What to do about a refusal, appended to its message (see :func:`explain_error`)."""


def explain_error(code: str | None) -> str:
    """The hint for an ``ERR`` code (``"; ..."``), or ``""`` when there is none."""
    return ERROR_HINTS.get(code or "", "")


class AxisFlag(enum.IntFlag):
    """Status bits of one axis, as reported by ``ST`` (two hex digits)."""

    STALL = 0x01
    """Latched: motion was commanded but the encoder did not follow."""
    ENCODER = 0x02
    """Latched: the AS5600 stopped answering or reports no magnet."""
    OUTSIDE_LIMITS = 0x04
    """The position is outside the soft limits (informational)."""
    WATCHDOG = 0x08
    """The command watchdog stopped this axis (cleared by TGT, EN, HOME, ZERO or CLR)."""
    DISABLED = 0x10
    """The axis does not step (DIS, or after a latched fault)."""
    NOT_HOMED = 0x20
    """No position reference yet: targets are refused until HOME or ZERO."""
    HOMING = 0x40
    """Sensorless homing is in progress."""
    MOVING = 0x80
    """The controller is commanding motion."""


LATCHED_FAULTS = AxisFlag.STALL | AxisFlag.ENCODER
"""Faults that stay set (and keep the axis disabled) until cleared with ``CLR``."""


def flag_names(flags: AxisFlag) -> tuple[str, ...]:
    """The names of the bits set in ``flags``, lowest bit first."""
    return tuple(f.name or hex(f.value) for f in AxisFlag if f in flags)


_CRC_TABLE: tuple[int, ...] = ()


def _crc_table() -> tuple[int, ...]:
    global _CRC_TABLE
    if not _CRC_TABLE:
        table = []
        for byte in range(256):
            crc = byte
            for _ in range(8):
                crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
            table.append(crc)
        _CRC_TABLE = tuple(table)
    return _CRC_TABLE


def crc8(data: bytes) -> int:
    """CRC-8/SMBUS of ``data`` (poly 0x07, init 0, no reflection); ``b"123456789"`` -> 0xF4."""
    table = _crc_table()
    crc = 0
    for byte in data:
        crc = table[crc ^ byte]
    return crc


# ---------------------------------------------------------------------- encoding
def _check_token(token: str) -> str:
    if not token or any(not ("!" <= ch <= "~") or ch == "*" for ch in token):
        raise SerialProtocolError(
            f"bad token {token!r}: tokens are non-empty printable ASCII without spaces or '*'"
        )
    return token


def encode_line(body: str) -> bytes:
    """Frame ``body`` (space-separated tokens) as one line: ``body + " *CC\\n"``."""
    head = (body + " ").encode("ascii")
    return head + b"*%02X\n" % crc8(head)


def encode_request(seq: int, command: str, *args: int | str) -> bytes:
    """One request frame, for instance ``encode_request(7, "TGT", 0, 150000)``."""
    if not 0 <= seq <= MAX_SEQ:
        raise SerialProtocolError(f"sequence number {seq} outside 0..{MAX_SEQ}")
    if len(args) > MAX_ARGS:
        raise SerialProtocolError(f"{command} has {len(args)} arguments; at most {MAX_ARGS}")
    tokens = [_check_token(command)]
    for arg in args:
        if isinstance(arg, bool) or not isinstance(arg, (int, str)):
            raise SerialProtocolError(f"argument {arg!r} of {command} must be an int or a token")
        tokens.append(_check_token(str(arg)))
    line = encode_line(" ".join([str(seq), *tokens]))
    if len(line) - 1 > MAX_REQUEST_LINE:
        raise SerialProtocolError(
            f"{command} frame is {len(line) - 1} bytes; the firmware takes {MAX_REQUEST_LINE}"
        )
    return line


def next_seq(seq: int) -> int:
    """The sequence number after ``seq`` (wrapping at MAX_SEQ)."""
    return (seq + 1) % (MAX_SEQ + 1)


# ---------------------------------------------------------------------- decoding
def split_frame(line: bytes) -> tuple[str, ...]:
    """Check a line's checksum and return its tokens (the line end may be included)."""
    if not isinstance(line, (bytes, bytearray)):
        raise SerialProtocolError("a frame must be bytes")
    raw = bytes(line)
    if raw.endswith(b"\n"):
        raw = raw[:-1]
    if raw.endswith(b"\r"):
        raw = raw[:-1]
    if not raw:
        raise SerialProtocolError("empty line")
    if any(not 0x20 <= byte <= 0x7E for byte in raw):
        raise SerialProtocolError(f"non-printable byte in line {raw[:40]!r}")
    star = raw.rfind(b"*")
    if star < 0:
        raise SerialProtocolError(f"no checksum ('*CC') in line {raw[:40]!r}")
    tail = raw[star + 1 :]
    if len(tail) != 2 or any(chr(b) not in "0123456789abcdefABCDEF" for b in tail):
        raise SerialProtocolError(f"bad checksum field {tail[:8]!r}: expected two hex digits")
    received = int(tail, 16)
    computed = crc8(raw[:star])
    if received != computed:
        raise FrameChecksumError(
            f"checksum mismatch: line says {received:02X}, its bytes give {computed:02X} "
            f"({raw[:40]!r})"
        )
    tokens = tuple(raw[:star].decode("ascii").split())
    if not tokens:
        raise SerialProtocolError("frame has no tokens")
    return tokens


def _parse_seq(token: str) -> int | None:
    if token == "-":
        return None
    if not token.isdigit() or not token.isascii() or len(token) > 5 or int(token) > MAX_SEQ:
        raise SerialProtocolError(f"bad sequence number {token!r}: expected 0..{MAX_SEQ} or '-'")
    return int(token)


def _parse_int(token: str, what: str) -> int:
    body = token[1:] if token.startswith("-") else token
    if not body or not body.isascii() or not body.isdigit() or len(body) > 10:
        raise SerialProtocolError(f"bad {what} {token!r}: expected a decimal integer")
    return int(token)


@dataclass(frozen=True)
class Request:
    """A host -> board frame."""

    seq: int
    command: str
    args: tuple[str, ...] = ()


@dataclass(frozen=True)
class Reply:
    """A board -> host answer: ``OK`` with fields, or ``ERR`` with a code."""

    seq: int | None
    """The request's sequence number; None when the board could not read it ("-")."""
    ok: bool
    command: str | None = None
    """The command an OK reply answers."""
    code: str | None = None
    """The error code of an ERR reply."""
    fields: tuple[str, ...] = ()
    """The OK reply's fields, or the ERR reply's detail (the axis concerned, if any)."""

    @property
    def error_axis(self) -> int | None:
        """The axis an ERR reply names, if it names one."""
        if self.ok or not self.fields:
            return None
        try:
            return _parse_int(self.fields[0], "axis")
        except SerialProtocolError:
            return None


@dataclass(frozen=True)
class ReadyLine:
    """The line a board prints after each reset."""

    board_id: str
    firmware: str
    axes: int


@dataclass(frozen=True)
class Identity:
    """The answer to ``ID``."""

    board_id: str
    firmware: str
    axes: int

    @property
    def firmware_major(self) -> int | None:
        head = self.firmware.split(".", 1)[0]
        return int(head) if head.isdigit() else None


@dataclass(frozen=True)
class AxisStatus:
    """One axis of an ``ST`` reply, in the board's units."""

    axis: int
    position_um: int
    target_um: int
    velocity_um_s: int
    flags: AxisFlag


def parse_request(line: bytes) -> Request:
    """Parse a host -> board frame (for tests, tools and fake boards)."""
    tokens = split_frame(line)
    seq = _parse_seq(tokens[0])
    if seq is None or len(tokens) < 2:
        raise SerialProtocolError("a request needs a sequence number and a command")
    if len(tokens) - 2 > MAX_ARGS:
        raise SerialProtocolError(f"a request carries at most {MAX_ARGS} arguments")
    return Request(seq=seq, command=tokens[1], args=tokens[2:])


def parse_ready(tokens: tuple[str, ...]) -> ReadyLine:
    values: dict[str, str] = {}
    for token in tokens[1:]:
        key, sep, value = token.partition("=")
        if not sep or not key or not value:
            raise SerialProtocolError(f"bad READY field {token!r}: expected key=value")
        values[key] = value
    try:
        board_id, firmware, axes = values["id"], values["fw"], values["axes"]
    except KeyError as missing:
        raise SerialProtocolError(f"READY line lacks {missing.args[0]}=") from None
    return ReadyLine(board_id=board_id, firmware=firmware, axes=_parse_int(axes, "axis count"))


def parse_line(line: bytes) -> Reply | ReadyLine:
    """Parse one board -> host line into a :class:`Reply` or a :class:`ReadyLine`."""
    tokens = split_frame(line)
    if tokens[0] == "READY":
        return parse_ready(tokens)
    seq = _parse_seq(tokens[0])
    if len(tokens) < 2 or tokens[1] not in ("OK", "ERR"):
        raise SerialProtocolError(f"reply {' '.join(tokens[:3])!r} is neither OK nor ERR")
    if len(tokens) < 3:
        raise SerialProtocolError(f"{tokens[1]} reply without a command or code")
    if tokens[1] == "OK":
        return Reply(seq=seq, ok=True, command=tokens[2], fields=tokens[3:])
    return Reply(seq=seq, ok=False, code=tokens[2], fields=tokens[3:])


def _expect(reply: Reply, command: str) -> None:
    if not reply.ok or reply.command != command:
        raise SerialProtocolError(f"expected an OK {command} reply, got {reply}")


def parse_identity(reply: Reply) -> Identity:
    """The fields of an ``OK ID <board> <fw> <axes>`` reply."""
    _expect(reply, "ID")
    if len(reply.fields) != 3:
        raise SerialProtocolError(f"ID reply needs 3 fields, got {len(reply.fields)}")
    board_id, firmware, axes = reply.fields
    return Identity(board_id=board_id, firmware=firmware, axes=_parse_int(axes, "axis count"))


def parse_state(reply: Reply) -> tuple[AxisStatus, ...]:
    """The axes of an ``OK ST`` reply: groups of ``<axis> <pos> <target> <vel> <flags>``."""
    _expect(reply, "ST")
    fields = reply.fields
    if not fields or len(fields) % 5 != 0:
        raise SerialProtocolError(f"ST reply needs groups of 5 fields, got {len(fields)}")
    states = []
    for i in range(0, len(fields), 5):
        axis, pos, tgt, vel, flags = fields[i : i + 5]
        if len(flags) != 2 or any(ch not in "0123456789abcdefABCDEF" for ch in flags):
            raise SerialProtocolError(f"bad flags {flags!r}: expected two hex digits")
        states.append(
            AxisStatus(
                axis=_parse_int(axis, "axis"),
                position_um=_parse_int(pos, "position"),
                target_um=_parse_int(tgt, "target"),
                velocity_um_s=_parse_int(vel, "velocity"),
                flags=AxisFlag(int(flags, 16)),
            )
        )
    return tuple(states)


def parse_counters(reply: Reply) -> dict[str, int]:
    """The ``key=value`` fields of an ``OK ERRS`` reply (the firmware's error counters)."""
    _expect(reply, "ERRS")
    counters: dict[str, int] = {}
    for token in reply.fields:
        key, sep, value = token.partition("=")
        if not sep or not key:
            raise SerialProtocolError(f"bad ERRS field {token!r}: expected key=value")
        counters[key] = _parse_int(value, f"counter {key}")
    return counters


# ---------------------------------------------------------------------- units
def metres_to_um(metres: float) -> int:
    """Metres to the integer micrometres the protocol carries (rounded to nearest)."""
    if not math.isfinite(metres):
        raise SerialProtocolError(f"cannot send a non-finite length ({metres!r})")
    return round(metres * 1e6)


def um_to_metres(um: int) -> float:
    """Protocol micrometres to metres."""
    return um / 1e6

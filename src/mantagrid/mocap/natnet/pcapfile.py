"""The framing of pcap and pcapng files: link-layer frames out, reading on past damage.

:func:`capture_frames` walks a classic pcap's records or a pcapng's blocks and yields each
link-layer frame (:class:`RawFrame`) in file order. What it cannot read it yields as a
:class:`CaptureDamage` instead of stopping, and goes on where it can:

- a file that ends inside a record or block (a capture cut short by a crash, the usual
  case) gives one damage with ``truncated`` set, after every whole frame before it;
- a damaged record header or block (a length that cannot be, a pcapng block whose trailing
  length differs from its leading one) is skipped by *resynchronising*: scanning forward,
  byte by byte, for the next place where a well-formed record or block starts. A pcapng
  block carries its type and its length at both ends, so a candidate is certain; a classic
  pcap record has only its header, so a candidate must be plausible (microseconds below a
  second, a captured length within the snap length and not above the original length, a
  time within a year of the last good record) and be followed by another plausible header
  or by the end of the file. When no candidate is found, the rest of the file is one
  damage (``resumed_at`` None).

Only a file whose very start cannot be read (not pcap or pcapng, or shorter than its
header) raises :class:`~mantagrid.errors.CaptureFileError`.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Iterator
from dataclasses import dataclass

from mantagrid.errors import CaptureFileError

PCAP_MAGICS = {
    b"\xd4\xc3\xb2\xa1": ("<", 1e-6),
    b"\xa1\xb2\xc3\xd4": (">", 1e-6),
    b"\x4d\x3c\xb2\xa1": ("<", 1e-9),
    b"\xa1\xb2\x3c\x4d": (">", 1e-9),
}
PCAPNG_SHB = 0x0A0D0D0A
PCAPNG_MAGIC = struct.pack("<I", PCAPNG_SHB)
_BYTE_ORDER_MAGIC = 0x1A2B3C4D
_PCAP_HEADER = 24
_PCAP_RECORD = 16
_MAX_PACKET = 262144
"""The largest captured length taken as plausible when the snap length is smaller or 0."""
_MAX_BLOCK = 1 << 26
"""A pcapng block longer than this (64 MiB) running past the end is damage, not a cut."""
_YEAR_S = 366 * 86400
_PCAPNG_TYPES = {
    PCAPNG_SHB,
    1,  # interface description
    2,  # obsolete packet
    3,  # simple packet
    4,  # name resolution
    5,  # interface statistics
    6,  # enhanced packet
    7,  # IRIG timestamp
    8,  # ARINC 429
    9,  # systemd journal export
    10,  # decryption secrets
    0x00000BAD,  # custom, may be copied
    0x40000BAD,  # custom, not to be copied
}


@dataclass(frozen=True, slots=True)
class RawFrame:
    """One link-layer frame of a capture."""

    timestamp_s: float
    linktype: int
    data: bytes


@dataclass(frozen=True, slots=True)
class CaptureDamage:
    """A stretch of a capture file that could not be read."""

    offset: int
    """The first byte not read."""
    length: int
    """How many bytes were not read."""
    reason: str
    """What was wrong there, e.g. ``bad pcapng block length 4294967295``."""
    unit: str
    """What was damaged: ``pcap record`` or ``pcapng block``."""
    truncated: bool
    """The file ends inside this stretch: it was cut short (nothing after it)."""
    resumed_at: int | None
    """Where reading went on (None: nothing after the stretch could be read)."""

    def describe(self) -> str:
        """One line: what was lost and why (the file name not included)."""
        if self.truncated:
            return (
                f"cut short: its last {self.length} byte(s), from byte {self.offset}, "
                f"are an incomplete {self.unit} (not read)"
            )
        if self.resumed_at is None:
            return (
                f"damaged at byte {self.offset}: {self.reason}; "
                f"the {self.length} byte(s) after it could not be read"
            )
        return (
            f"damaged at byte {self.offset}: {self.reason}; "
            f"skipped {self.length} byte(s), went on at byte {self.resumed_at}"
        )


def capture_format(head: bytes) -> str | None:
    """``pcap`` or ``pcapng`` from a file's first four bytes (None: neither)."""
    if head[:4] in PCAP_MAGICS:
        return "pcap"
    if head[:4] == PCAPNG_MAGIC:
        return "pcapng"
    return None


def capture_frames(data: bytes, name: str = "capture") -> Iterator[RawFrame | CaptureDamage]:
    """The frames of a pcap or pcapng file, with a damage wherever some could not be read."""
    kind = capture_format(data)
    if kind == "pcap":
        return _pcap_frames(data, name)
    if kind == "pcapng":
        return _pcapng_frames(data, name)
    raise CaptureFileError(
        f"{name}: not a capture file: neither pcap nor pcapng (it starts with {data[:4].hex()})"
    )


# ---------------------------------------------------------------- classic pcap
@dataclass(frozen=True, slots=True)
class _PcapLayout:
    order: str
    resolution: float
    fraction_limit: int
    max_captured: int
    linktype: int

    def header(self, data: bytes, at: int, near_s: int | None) -> tuple[int, int, int] | None:
        """(seconds, fraction, captured) of a plausible record header at ``at``, else None."""
        if at + _PCAP_RECORD > len(data):
            return None
        seconds, fraction, captured, original = struct.unpack_from(self.order + "IIII", data, at)
        if fraction >= self.fraction_limit or captured > self.max_captured:
            return None
        if captured > original:
            return None
        if near_s is not None and not near_s - _YEAR_S <= seconds <= near_s + _YEAR_S:
            return None
        return seconds, fraction, captured


def _pcap_frames(data: bytes, name: str) -> Iterator[RawFrame | CaptureDamage]:
    order, resolution = PCAP_MAGICS[data[:4]]
    if len(data) < _PCAP_HEADER:
        raise CaptureFileError(
            f"{name}: pcap header cut short ({len(data)} of {_PCAP_HEADER} bytes): nothing to read"
        )
    snaplen, linktype = struct.unpack_from(order + "II", data, 16)
    layout = _PcapLayout(
        order,
        resolution,
        1_000_000 if resolution == 1e-6 else 1_000_000_000,
        max(snaplen, _MAX_PACKET),
        linktype & 0x0FFFFFFF,
    )
    offset = _PCAP_HEADER
    last_s: int | None = None
    while offset < len(data):
        header = layout.header(data, offset, last_s)
        if header is not None and offset + _PCAP_RECORD + header[2] <= len(data):
            seconds, fraction, captured = header
            start = offset + _PCAP_RECORD
            yield RawFrame(
                seconds + fraction * resolution, layout.linktype, data[start : start + captured]
            )
            last_s = seconds
            offset = start + captured
            continue
        past_end = True
        if offset + _PCAP_RECORD > len(data):
            reason = "incomplete record header at the end of the file"
        elif header is None:
            past_end = False
            reason = "implausible record header " + data[offset : offset + _PCAP_RECORD].hex()
        else:
            reason = f"record of {header[2]} bytes runs past the end of the file"
        resume = _pcap_resync(data, offset + 1, layout, last_s)
        yield _damage(data, offset, resume, reason, "pcap record", past_end)
        if resume is None:
            return
        offset = resume


def _pcap_resync(data: bytes, start: int, layout: _PcapLayout, near_s: int | None) -> int | None:
    for at in range(start, len(data) - _PCAP_RECORD + 1):
        header = layout.header(data, at, near_s)
        if header is None:
            continue
        end = at + _PCAP_RECORD + header[2]
        if end == len(data) or (
            end < len(data) and layout.header(data, end, header[0]) is not None
        ):
            return at
    return None


# ---------------------------------------------------------------- pcapng
@dataclass
class _Section:
    order: str = "<"
    interfaces: list[tuple[int, float]] | None = None  # (linktype, seconds per tick)

    def interface(self, index: int) -> tuple[int, float] | None:
        if self.interfaces is None or not 0 <= index < len(self.interfaces):
            return None
        return self.interfaces[index]


def _pcapng_frames(data: bytes, name: str) -> Iterator[RawFrame | CaptureDamage]:
    section = _Section()
    offset = 0
    while offset < len(data):
        block = _pcapng_block(data, offset, section.order)
        if isinstance(block, str):
            resume = _pcapng_resync(data, offset + 1, section.order)
            if offset == 0 and resume is None:
                raise CaptureFileError(
                    f"{name}: pcapng section header unreadable ({block}): nothing to read"
                )
            yield _damage(
                data, offset, resume, block, "pcapng block", block.endswith("end of the file")
            )
            if resume is None:
                return
            offset = resume
            continue
        block_type, length, order = block
        body = data[offset + 8 : offset + length - 4]
        problem = _pcapng_body(block_type, body, order, section)
        if isinstance(problem, RawFrame):
            yield problem
        elif problem is not None:
            yield CaptureDamage(offset, length, problem, "pcapng block", False, offset + length)
        offset += length


def _pcapng_block(data: bytes, at: int, order: str) -> tuple[int, int, str] | str:
    """(type, length, byte order) of a well-formed block at ``at``, else what is wrong."""
    if at + 12 > len(data):
        return "incomplete block header at the end of the file"
    block_type = struct.unpack_from("<I", data, at)[0]
    if block_type == PCAPNG_SHB:
        magic = data[at + 8 : at + 12]
        if magic == struct.pack("<I", _BYTE_ORDER_MAGIC):
            order = "<"
        elif magic == struct.pack(">I", _BYTE_ORDER_MAGIC):
            order = ">"
        else:
            return f"bad byte-order magic {magic.hex()}"
    else:
        block_type = struct.unpack_from(order + "I", data, at)[0]
    length: int = struct.unpack_from(order + "I", data, at + 4)[0]
    if length < 12 or length % 4:
        return f"bad pcapng block length {length}"
    if at + length > len(data):
        if block_type not in _PCAPNG_TYPES or length > _MAX_BLOCK:
            return f"bad pcapng block length {length}"
        return f"block of {length} bytes runs past the end of the file"
    trailer = struct.unpack_from(order + "I", data, at + length - 4)[0]
    if trailer != length:
        return f"pcapng block length {length} at its start but {trailer} at its end"
    return block_type, length, order


_TYPE_PATTERNS = {
    order: re.compile(b"|".join(re.escape(struct.pack(order + "I", t)) for t in _PCAPNG_TYPES))
    for order in ("<", ">")
}
"""Where a block of a known type may start, found at C speed (then checked in full)."""


def _pcapng_resync(data: bytes, start: int, order: str) -> int | None:
    at = start
    pattern = _TYPE_PATTERNS[order]
    while (found := pattern.search(data, at)) is not None:
        at = found.start()
        if not isinstance(_pcapng_block(data, at, order), str):
            return at
        at += 1
    return None


def _pcapng_body(
    block_type: int, body: bytes, order: str, section: _Section
) -> RawFrame | str | None:
    """The frame of a packet block, a problem with the block's body, or None (other block)."""
    if block_type == PCAPNG_SHB:
        section.order = order
        section.interfaces = []
    elif block_type == 1:  # interface description
        if len(body) < 8:
            return "truncated interface description block"
        if section.interfaces is None:
            section.interfaces = []
        linktype = struct.unpack_from(order + "H", body)[0]
        section.interfaces.append((linktype, _tsresol(body[8:], order)))
    elif block_type in (6, 2):  # enhanced / obsolete packet block
        return _packet_block(block_type, body, order, section)
    elif block_type == 3:  # simple packet block: interface 0, no timestamp
        interface = section.interface(0)
        if interface is None or len(body) < 4:
            return "simple packet block without an interface"
        original = struct.unpack_from(order + "I", body)[0]
        return RawFrame(0.0, interface[0], body[4 : 4 + original])
    return None


def _packet_block(block_type: int, body: bytes, order: str, section: _Section) -> RawFrame | str:
    if len(body) < 20:
        return "truncated packet block"
    if block_type == 6:
        index, high, low, captured, _ = struct.unpack_from(order + "IIIII", body)
    else:
        index, _, high, low, captured, _ = struct.unpack_from(order + "HHIIII", body)
    interface = section.interface(index)
    if interface is None:
        return f"packet on undeclared interface {index}"
    if 20 + captured > len(body):
        return f"packet block shorter than its captured length {captured}"
    linktype, tick = interface
    return RawFrame(((high << 32) | low) * tick, linktype, body[20 : 20 + captured])


def _tsresol(options: bytes, order: str) -> float:
    """Seconds per timestamp tick from the ``if_tsresol`` option (default microseconds)."""
    offset = 0
    while offset + 4 <= len(options):
        code, length = struct.unpack_from(order + "HH", options, offset)
        offset += 4
        if code == 0:
            break
        if code == 9 and length >= 1 and offset < len(options):
            value = options[offset]
            exponent = value & 0x7F
            return float(2.0 ** (-exponent) if value & 0x80 else 10.0 ** (-exponent))
        offset += (length + 3) & ~3
    return 1e-6


def _damage(
    data: bytes, offset: int, resume: int | None, reason: str, unit: str, past_end: bool
) -> CaptureDamage:
    if resume is not None:
        return CaptureDamage(offset, resume - offset, reason, unit, False, resume)
    return CaptureDamage(offset, len(data) - offset, reason, unit, past_end, None)

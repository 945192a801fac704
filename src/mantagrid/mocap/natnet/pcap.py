"""UDP payloads out of pcap and pcapng capture files, with the standard library only.

Reads classic pcap (micro- or nanosecond, either byte order) and pcapng (section header,
interface description with ``if_tsresol``, enhanced / simple / obsolete packet blocks;
other blocks are skipped); the file framing is :mod:`.pcapfile`. Link types: Ethernet
(with 802.1Q / QinQ tags), BSD loopback (NULL and LOOP), raw IPv4, Linux cooked SLL and
SLL2. IPv4 fragments are reassembled, so a NatNet frame larger than the MTU comes out
whole; IPv6 and non-UDP packets are skipped.

Two ways to read:

- :func:`read_capture` / :func:`parse_capture` keep everything readable: a capture cut
  short or damaged in the middle gives every datagram of its whole records and blocks,
  and :attr:`Capture.damage` says what could not be read (see :mod:`.pcapfile`);
- :func:`read_udp` / :func:`udp_datagrams` are strict: any damage raises
  :class:`~mantagrid.errors.CaptureFileError` (the generator has yielded what came before).

Both raise :class:`~mantagrid.errors.CaptureFileError` for a file that is not a capture.
"""

from __future__ import annotations

import socket
import struct
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from mantagrid.errors import CaptureFileError
from mantagrid.mocap.natnet.pcapfile import (
    CaptureDamage,
    RawFrame,
    capture_format,
    capture_frames,
)

LINKTYPE_NULL = 0
LINKTYPE_ETHERNET = 1
LINKTYPE_RAW = 101
LINKTYPE_LOOP = 108
LINKTYPE_LINUX_SLL = 113
LINKTYPE_IPV4 = 228
LINKTYPE_LINUX_SLL2 = 276
_RAW_ALIASES = {12, 14, LINKTYPE_RAW, LINKTYPE_IPV4}

_ETHERTYPE_IPV4 = 0x0800
_ETHERTYPE_VLAN = {0x8100, 0x88A8, 0x9100}
_AF_INET_VALUES = {2}
_IPPROTO_UDP = 17


@dataclass(frozen=True, slots=True)
class UdpDatagram:
    """One UDP datagram from a capture."""

    timestamp_s: float
    """Capture time, seconds since the Unix epoch."""
    src: str
    src_port: int
    dst: str
    dst_port: int
    payload: bytes


@dataclass(frozen=True, slots=True)
class Capture:
    """What a capture file holds: its UDP datagrams and the stretches that were unreadable."""

    name: str
    format: str
    """``pcap`` or ``pcapng``."""
    size: int
    datagrams: tuple[UdpDatagram, ...]
    damage: tuple[CaptureDamage, ...]
    """In file order; a capture cut short ends with one whose ``truncated`` is set."""
    incomplete_fragments: int = 0
    """IPv4 datagrams of which some fragments were captured but not all (not in datagrams)."""

    @property
    def truncated_bytes(self) -> int:
        """How many bytes at the end are an incomplete record or block (0: none)."""
        if self.damage and self.damage[-1].truncated:
            return self.damage[-1].length
        return 0

    @property
    def damaged(self) -> bool:
        """Something other than an incomplete tail could not be read."""
        return any(not d.truncated for d in self.damage)

    def udp_ports(self) -> Counter[int]:
        """How many datagrams each UDP port (source or destination) is in."""
        ports: Counter[int] = Counter()
        for d in self.datagrams:
            ports.update({d.src_port, d.dst_port})
        return ports


def is_capture_file(path: Path) -> bool:
    """True when the file starts like a pcap or pcapng capture."""
    try:
        with path.open("rb") as handle:
            head = handle.read(4)
    except OSError:
        return False
    return capture_format(head) is not None


def read_capture(path: str | Path) -> Capture:
    """Every readable UDP-over-IPv4 datagram of a pcap or pcapng file, and what was not."""
    file = Path(path)
    return parse_capture(_read(file), str(file))


def parse_capture(data: bytes, name: str = "capture") -> Capture:
    """:func:`read_capture` for the bytes of a file."""
    datagrams: list[UdpDatagram] = []
    damage: list[CaptureDamage] = []
    reassembler = _Reassembler()
    for item in capture_frames(data, name):
        if isinstance(item, CaptureDamage):
            damage.append(item)
            continue
        datagram = _datagram(reassembler, item)
        if datagram is not None:
            datagrams.append(datagram)
    return Capture(
        name,
        capture_format(data) or "",
        len(data),
        tuple(datagrams),
        tuple(damage),
        reassembler.incomplete,
    )


def read_udp(path: str | Path) -> list[UdpDatagram]:
    """Every UDP-over-IPv4 datagram in a pcap or pcapng file; any damage raises."""
    file = Path(path)
    return list(udp_datagrams(_read(file), name=str(file)))


def udp_datagrams(data: bytes, name: str = "capture") -> Iterator[UdpDatagram]:
    """UDP datagrams from the bytes of a pcap or pcapng file; damage raises when reached."""
    reassembler = _Reassembler()
    for item in capture_frames(data, name):
        if isinstance(item, CaptureDamage):
            raise CaptureFileError(f"{name}: {item.describe()}")
        datagram = _datagram(reassembler, item)
        if datagram is not None:
            yield datagram


def _read(file: Path) -> bytes:
    try:
        return file.read_bytes()
    except OSError as exc:
        raise CaptureFileError(f"cannot read capture {file}: {exc.strerror or exc}") from None


def _datagram(reassembler: _Reassembler, frame: RawFrame) -> UdpDatagram | None:
    packet = _ipv4_packet(frame.linktype, frame.data)
    if packet is None:
        return None
    return reassembler.feed(frame.timestamp_s, packet)


def _ipv4_packet(linktype: int, frame: bytes) -> bytes | None:
    """The IPv4 packet inside a link-layer frame, or None when it is something else."""
    if linktype == LINKTYPE_ETHERNET:
        offset, ethertype = 14, _u16(frame, 12)
        while ethertype in _ETHERTYPE_VLAN:
            ethertype = _u16(frame, offset + 2)
            offset += 4
    elif linktype in (LINKTYPE_NULL, LINKTYPE_LOOP):
        if len(frame) < 4:
            return None
        family_le, family_be = (
            struct.unpack_from("<I", frame)[0],
            struct.unpack_from(">I", frame)[0],
        )
        if family_le not in _AF_INET_VALUES and family_be not in _AF_INET_VALUES:
            return None
        return frame[4:]
    elif linktype in _RAW_ALIASES:
        return frame if frame[:1] and frame[0] >> 4 == 4 else None
    elif linktype == LINKTYPE_LINUX_SLL:
        offset, ethertype = 16, _u16(frame, 14)
    elif linktype == LINKTYPE_LINUX_SLL2:
        offset, ethertype = 20, _u16(frame, 0)
    else:
        return None
    if ethertype != _ETHERTYPE_IPV4:
        return None
    return frame[offset:]


def _u16(data: bytes, offset: int) -> int:
    if offset + 2 > len(data):
        return -1
    value: int = struct.unpack_from(">H", data, offset)[0]
    return value


class _Reassembler:
    """IPv4 datagrams from packets, putting fragmented ones back together."""

    def __init__(self) -> None:
        self._pending: dict[tuple[bytes, bytes, int], dict[int, bytes]] = {}
        self._total: dict[tuple[bytes, bytes, int], int] = {}

    @property
    def incomplete(self) -> int:
        """Datagrams with fragments still missing."""
        return len(self._pending)

    def feed(self, timestamp_s: float, packet: bytes) -> UdpDatagram | None:
        if len(packet) < 20 or packet[0] >> 4 != 4:
            return None
        header_length = (packet[0] & 0x0F) * 4
        total_length = _u16(packet, 2)
        if header_length < 20 or total_length < header_length or len(packet) < header_length:
            return None
        packet = packet[: min(total_length, len(packet))]
        if packet[9] != _IPPROTO_UDP:
            return None
        flags_fragment = _u16(packet, 6)
        more = bool(flags_fragment & 0x2000)
        fragment_offset = (flags_fragment & 0x1FFF) * 8
        src, dst = packet[12:16], packet[16:20]
        payload = packet[header_length:]
        if more or fragment_offset:
            key = (src, dst, _u16(packet, 4))
            parts = self._pending.setdefault(key, {})
            parts[fragment_offset] = payload
            if not more:
                self._total[key] = fragment_offset + len(payload)
            whole = self._assemble(key)
            if whole is None:
                return None
            payload = whole
        return _udp(timestamp_s, src, dst, payload)

    def _assemble(self, key: tuple[bytes, bytes, int]) -> bytes | None:
        total = self._total.get(key)
        if total is None:
            return None
        parts = self._pending[key]
        position = 0
        chunks = []
        for start in sorted(parts):
            if start > position:
                return None  # a hole: wait for more fragments
            chunk = parts[start][position - start :]
            chunks.append(chunk)
            position = max(position, start + len(parts[start]))
        if position < total:
            return None
        del self._pending[key], self._total[key]
        return b"".join(chunks)[:total]


def _udp(timestamp_s: float, src: bytes, dst: bytes, segment: bytes) -> UdpDatagram | None:
    if len(segment) < 8:
        return None
    src_port, dst_port, length = struct.unpack_from(">HHH", segment)
    end = length if 8 <= length <= len(segment) else len(segment)
    return UdpDatagram(
        timestamp_s,
        socket.inet_ntoa(src),
        src_port,
        socket.inet_ntoa(dst),
        dst_port,
        segment[8:end],
    )

"""UDP payloads out of pcap and pcapng capture files, with the standard library only.

Reads classic pcap (micro- or nanosecond, either byte order) and pcapng (section header,
interface description with ``if_tsresol``, enhanced / simple / obsolete packet blocks;
other blocks are skipped). Link types: Ethernet (with 802.1Q / QinQ tags), BSD loopback
(NULL and LOOP), raw IPv4, Linux cooked SLL and SLL2. IPv4 fragments are reassembled, so
a NatNet frame larger than the MTU comes out whole; IPv6 and non-UDP packets are skipped.
A malformed or truncated file raises :class:`~mantagrid.errors.CaptureFileError`.
"""

from __future__ import annotations

import socket
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from mantagrid.errors import CaptureFileError

LINKTYPE_NULL = 0
LINKTYPE_ETHERNET = 1
LINKTYPE_RAW = 101
LINKTYPE_LOOP = 108
LINKTYPE_LINUX_SLL = 113
LINKTYPE_IPV4 = 228
LINKTYPE_LINUX_SLL2 = 276
_RAW_ALIASES = {12, 14, LINKTYPE_RAW, LINKTYPE_IPV4}

_PCAP_MAGICS = {
    b"\xd4\xc3\xb2\xa1": ("<", 1e-6),
    b"\xa1\xb2\xc3\xd4": (">", 1e-6),
    b"\x4d\x3c\xb2\xa1": ("<", 1e-9),
    b"\xa1\xb2\x3c\x4d": (">", 1e-9),
}
_PCAPNG_SHB = 0x0A0D0D0A
_PCAPNG_BYTE_ORDER_MAGIC = 0x1A2B3C4D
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
class _Frame:
    timestamp_s: float
    linktype: int
    data: bytes


def is_capture_file(path: Path) -> bool:
    """True when the file starts like a pcap or pcapng capture."""
    try:
        with path.open("rb") as handle:
            head = handle.read(4)
    except OSError:
        return False
    return head in _PCAP_MAGICS or head == struct.pack("<I", _PCAPNG_SHB)


def read_udp(path: str | Path) -> list[UdpDatagram]:
    """Every UDP-over-IPv4 datagram in a pcap or pcapng file, in capture order."""
    file = Path(path)
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise CaptureFileError(f"cannot read capture {file}: {exc.strerror or exc}") from None
    return list(udp_datagrams(data, name=str(file)))


def udp_datagrams(data: bytes, name: str = "capture") -> Iterator[UdpDatagram]:
    """UDP datagrams from the bytes of a pcap or pcapng file."""
    reassembler = _Reassembler()
    for frame in _frames(data, name):
        packet = _ipv4_packet(frame.linktype, frame.data)
        if packet is None:
            continue
        datagram = reassembler.feed(frame.timestamp_s, packet)
        if datagram is not None:
            yield datagram


def _frames(data: bytes, name: str) -> Iterator[_Frame]:
    head = data[:4]
    if head in _PCAP_MAGICS:
        return _pcap_frames(data, name)
    if len(data) >= 4 and struct.unpack_from("<I", data)[0] == _PCAPNG_SHB:
        return _pcapng_frames(data, name)
    raise CaptureFileError(f"{name} is neither a pcap nor a pcapng file (magic {head.hex()})")


def _pcap_frames(data: bytes, name: str) -> Iterator[_Frame]:
    order, resolution = _PCAP_MAGICS[data[:4]]
    if len(data) < 24:
        raise CaptureFileError(f"{name}: truncated pcap header")
    linktype = struct.unpack_from(order + "I", data, 20)[0] & 0x0FFFFFFF
    record = struct.Struct(order + "IIII")
    offset = 24
    while offset < len(data):
        if offset + record.size > len(data):
            raise CaptureFileError(f"{name}: truncated pcap record header at byte {offset}")
        seconds, fraction, captured, _ = record.unpack_from(data, offset)
        offset += record.size
        if offset + captured > len(data):
            raise CaptureFileError(f"{name}: truncated pcap record at byte {offset}")
        yield _Frame(seconds + fraction * resolution, linktype, data[offset : offset + captured])
        offset += captured


def _pcapng_frames(data: bytes, name: str) -> Iterator[_Frame]:
    order = "<"
    interfaces: list[tuple[int, float]] = []  # (linktype, seconds per tick)
    offset = 0
    while offset < len(data):
        if offset + 12 > len(data):
            raise CaptureFileError(f"{name}: truncated pcapng block at byte {offset}")
        block_type = struct.unpack_from("<I", data, offset)[0]
        if block_type == _PCAPNG_SHB:
            magic = struct.unpack_from("<I", data, offset + 8)[0]
            if magic == _PCAPNG_BYTE_ORDER_MAGIC:
                order = "<"
            elif magic == struct.unpack("<I", struct.pack(">I", _PCAPNG_BYTE_ORDER_MAGIC))[0]:
                order = ">"
            else:
                raise CaptureFileError(f"{name}: bad pcapng byte-order magic at byte {offset}")
            interfaces = []
        length = struct.unpack_from(order + "I", data, offset + 4)[0]
        if length < 12 or length % 4 or offset + length > len(data):
            raise CaptureFileError(f"{name}: bad pcapng block length {length} at byte {offset}")
        body = data[offset + 8 : offset + length - 4]
        offset += length
        if block_type == 1:  # interface description
            if len(body) < 8:
                raise CaptureFileError(f"{name}: truncated interface description block")
            linktype = struct.unpack_from(order + "H", body)[0]
            interfaces.append((linktype, _tsresol(body[8:], order)))
        elif block_type in (6, 2):  # enhanced / obsolete packet block
            yield _packet_block(block_type, body, order, interfaces, name)
        elif block_type == 3:  # simple packet block: interface 0, no timestamp
            if not interfaces or len(body) < 4:
                raise CaptureFileError(f"{name}: simple packet block without an interface")
            original = struct.unpack_from(order + "I", body)[0]
            yield _Frame(0.0, interfaces[0][0], body[4 : 4 + original])


def _packet_block(
    block_type: int, body: bytes, order: str, interfaces: list[tuple[int, float]], name: str
) -> _Frame:
    if len(body) < 20:
        raise CaptureFileError(f"{name}: truncated packet block")
    if block_type == 6:
        interface, high, low, captured, _ = struct.unpack_from(order + "IIIII", body)
    else:
        interface, _, high, low, captured, _ = struct.unpack_from(order + "HHIIII", body)
    start = 20
    if interface >= len(interfaces):
        raise CaptureFileError(f"{name}: packet on undeclared interface {interface}")
    if start + captured > len(body):
        raise CaptureFileError(f"{name}: packet block shorter than its captured length")
    linktype, tick = interfaces[interface]
    return _Frame(((high << 32) | low) * tick, linktype, body[start : start + captured])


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

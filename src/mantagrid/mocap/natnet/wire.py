"""The NatNet wire primitives: the packet header, fixed name fields, a bounds-checked reader.

:class:`Cursor` reads little-endian fields from a slice of a packet and raises
:class:`~mantagrid.errors.NatNetDecodeError` instead of running past its end; every count it
reads is checked against the bytes left before anything is allocated or looped over.
:class:`Block` checks the byte count NatNet 4.1+ puts after each block's item count.
Used by :mod:`.decode` (and the header constants by :mod:`.encode`).
"""

from __future__ import annotations

import struct
from typing import Any

from mantagrid.errors import NatNetDecodeError
from mantagrid.mocap.natnet.messages import Vec3

HEADER = struct.Struct("<HH")
"""Every packet starts with ``uint16 message id, uint16 body length`` (little-endian)."""
NAME_FIELD = 256
"""Names in the sender block and the server info are fixed 256-byte, NUL-padded fields."""
SENDER_SIZE = NAME_FIELD + 8
"""sSender: a 256-byte name, the app version and the NatNet version (4 bytes each)."""

I32 = struct.Struct("<i")
U16 = struct.Struct("<H")
F32 = struct.Struct("<f")
VEC3 = struct.Struct("<3f")
QUAT = struct.Struct("<4f")


class Cursor:
    """Reads little-endian fields from ``buf[pos:end]``; running past ``end`` raises."""

    __slots__ = ("buf", "end", "pos")

    def __init__(self, buf: bytes, pos: int, end: int) -> None:
        self.buf = buf
        self.pos = pos
        self.end = end

    @property
    def left(self) -> int:
        return self.end - self.pos

    def take(self, size: int) -> int:
        """Claim ``size`` bytes and return where they start."""
        pos = self.pos
        if size > self.end - pos:
            raise NatNetDecodeError(
                f"truncated: {size} more bytes needed at offset {pos}, {self.end - pos} left"
            )
        self.pos = pos + size
        return pos

    def unpack(self, fmt: struct.Struct) -> tuple[Any, ...]:
        return fmt.unpack_from(self.buf, self.take(fmt.size))

    def i32(self) -> int:
        value: int = I32.unpack_from(self.buf, self.take(4))[0]
        return value

    def u16(self) -> int:
        value: int = U16.unpack_from(self.buf, self.take(2))[0]
        return value

    def f32(self) -> float:
        value: float = F32.unpack_from(self.buf, self.take(4))[0]
        return value

    def vec3(self) -> Vec3:
        x, y, z = VEC3.unpack_from(self.buf, self.take(12))
        return (x, y, z)

    def quat(self) -> tuple[float, float, float, float]:
        qx, qy, qz, qw = QUAT.unpack_from(self.buf, self.take(16))
        return (qx, qy, qz, qw)

    def count(self, what: str, min_item_size: int) -> int:
        """An int32 count whose items (``min_item_size`` bytes at least) fit what is left."""
        n = self.i32()
        if n < 0 or n * min_item_size > self.end - self.pos:
            raise NatNetDecodeError(
                f"bad {what} count {n} at offset {self.pos - 4} ({self.end - self.pos} bytes left)"
            )
        return n

    def cstr(self) -> str:
        """A NUL-terminated string (UTF-8; undecodable bytes survive as surrogates)."""
        try:
            nul = self.buf.index(0, self.pos, self.end)
        except ValueError:
            raise NatNetDecodeError(f"unterminated string at offset {self.pos}") from None
        text = self.buf[self.pos : nul].decode("utf-8", "surrogateescape")
        self.pos = nul + 1
        return text

    def vec3s(self, n: int) -> tuple[Vec3, ...]:
        start = self.take(12 * n)
        flat = struct.unpack_from(f"<{3 * n}f", self.buf, start)
        return tuple(zip(flat[0::3], flat[1::3], flat[2::3], strict=True))

    def floats(self, n: int) -> tuple[float, ...]:
        return struct.unpack_from(f"<{n}f", self.buf, self.take(4 * n))

    def ints(self, n: int) -> tuple[int, ...]:
        return struct.unpack_from(f"<{n}i", self.buf, self.take(4 * n))


def fixed_str(buf: bytes, start: int, size: int) -> str:
    raw = buf[start : start + size]
    nul = raw.find(0)
    return (raw if nul < 0 else raw[:nul]).decode("utf-8", "surrogateescape")


def tail_str(buf: bytes, start: int, end: int) -> str:
    nul = buf.find(0, start, end)
    return buf[start : end if nul < 0 else nul].decode("utf-8", "surrogateescape")


class Block:
    """The NatNet 4.1+ byte count after a block's item count: checked when the block ends."""

    __slots__ = ("cursor", "size", "start", "what")

    def __init__(self, cursor: Cursor, what: str, sized: bool) -> None:
        self.cursor = cursor
        self.what = what
        self.size = -1
        self.start = 0
        if sized:
            size = cursor.i32()
            if size < 0 or size > cursor.left:
                raise NatNetDecodeError(f"bad {what} byte count {size} ({cursor.left} left)")
            self.size = size
            self.start = cursor.pos

    def close(self) -> None:
        if self.size >= 0 and self.cursor.pos - self.start != self.size:
            raise NatNetDecodeError(
                f"{self.what} block declares {self.size} bytes but holds "
                f"{self.cursor.pos - self.start}"
            )

"""Decoding NatNet packets (bitstream 2.0 to 4.x) with :mod:`struct`.

Every malformed input raises :class:`~mantagrid.errors.NatNetDecodeError`: each count is
checked against the bytes left before anything is allocated or looped over, so garbage can
neither hang the decoder nor make it allocate much. Bytes after the length the header
declares are ignored (NatNetLib's own clients append a NUL to empty requests), but a frame
or a model definition must fill its declared body exactly: leftover bytes are an error,
which is what reading a packet with the wrong bitstream version usually produces.

The layouts follow OptiTrack's PacketClient.cpp and NatNetClient.py; in short, for a frame:
frame number; marker sets; legacy unlabeled markers; rigid bodies (markers inside the body
below 3.0, mean error from 2.0, params from 2.6); skeletons (2.1+); assets (4.1+); labeled
markers (2.3+; params 2.6+, residual 3.0+); force plates (2.9+); devices (2.11+); then the
suffix: software latency (< 3.0), timecode, subframe, timestamp (double from 2.7, else
float), three uint64 clock stamps (3.0+), a precision timestamp (4.1+), params, end tag.
From 4.1 every block count is followed by the block's size in bytes.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any, TypeVar

from mantagrid.errors import ConfigError, NatNetDecodeError
from mantagrid.mocap.natnet import messages as msg
from mantagrid.mocap.natnet.wire import (
    HEADER,
    I32,
    NAME_FIELD,
    SENDER_SIZE,
    Block,
    Cursor,
    fixed_str,
    tail_str,
)

_T = TypeVar("_T")

_U32X2 = struct.Struct("<II")
_U64 = struct.Struct("<Q")
_U64X2 = struct.Struct("<QQ")
_U64X3 = struct.Struct("<QQQ")
_F64 = struct.Struct("<d")
_VERSION = struct.Struct("<4B")
_CONNECTION = struct.Struct("<QHB4B")
_RB_HEAD = struct.Struct("<i3f4f")  # id, position, quaternion
_RB_3 = struct.Struct("<i3f4ffH")  # ... mean error, params
_ASSET_RB = _RB_3
_ASSET_MARKER = struct.Struct("<i3ffHf")
_LABELED_3 = struct.Struct("<i3ffHf")  # id, position, size, params, residual
_LABELED_26 = struct.Struct("<i3ffH")
_LABELED_23 = struct.Struct("<i3ff")
_RB_DESC_HEAD = struct.Struct("<ii3f")  # id, parent id, offset
_FP_DIMS = struct.Struct("<ff3f")
_FP_MATRIX = struct.Struct("<144f")
_FP_CORNERS = struct.Struct("<12f")
_FP_TYPES = struct.Struct("<ii")
_MARKER_DESC_TAIL = struct.Struct("<i3ffH")


# ---------------------------------------------------------------- frame of data
def _rigid_bodies(c: Cursor, n: int, v: msg.Version) -> tuple[msg.RigidBodyPose, ...]:
    if v.major >= 3:
        start = c.take(_RB_3.size * n)
        buf = c.buf
        unpack = _RB_3.unpack_from
        size = _RB_3.size
        out = []
        for i in range(n):
            rid, x, y, z, qx, qy, qz, qw, err, params = unpack(buf, start + i * size)
            out.append(
                msg.RigidBodyPose(
                    rid, (x, y, z), (qx, qy, qz, qw), bool(params & 1), err, params & 0xFFFE
                )
            )
        return tuple(out)
    return tuple(_rigid_body_2x(c, v) for _ in range(n))


def _rigid_body_2x(c: Cursor, v: msg.Version) -> msg.RigidBodyPose:
    rid, x, y, z, qx, qy, qz, qw = c.unpack(_RB_HEAD)
    m = c.count("rigid body marker", 20)
    positions = c.vec3s(m)
    ids = c.ints(m)
    sizes = c.floats(m)
    markers = tuple(
        msg.RigidBodyMarker(p, i, s) for p, i, s in zip(positions, ids, sizes, strict=True)
    )
    err = c.f32()
    params = c.u16() if v >= (2, 6) else 1
    return msg.RigidBodyPose(
        rid, (x, y, z), (qx, qy, qz, qw), bool(params & 1), err, params & 0xFFFE, markers
    )


def _rigid_body_min_size(v: msg.Version) -> int:
    if v.major >= 3:
        return _RB_3.size
    return _RB_HEAD.size + 4 + 4 + (2 if v >= (2, 6) else 0)


def _labeled_markers(c: Cursor, n: int, v: msg.Version) -> tuple[msg.LabeledMarker, ...]:
    if v.major >= 3:
        fmt = _LABELED_3
    elif v >= (2, 6):
        fmt = _LABELED_26
    else:
        fmt = _LABELED_23
    start = c.take(fmt.size * n)
    out = []
    for i in range(n):
        fields = fmt.unpack_from(c.buf, start + i * fmt.size)
        params = fields[5] if len(fields) > 5 else 0
        residual = fields[6] if len(fields) > 6 else 0.0
        out.append(
            msg.LabeledMarker(
                fields[0], (fields[1], fields[2], fields[3]), fields[4], params, residual
            )
        )
    return tuple(out)


def _analog(c: Cursor, what: str) -> msg.AnalogData:
    ident = c.i32()
    n_channels = c.count(f"{what} channel", 4)
    channels = []
    for _ in range(n_channels):
        n_frames = c.count(f"{what} sample", 4)
        channels.append(c.floats(n_frames))
    return msg.AnalogData(ident, tuple(channels))


def _asset(c: Cursor) -> msg.Asset:
    ident = c.i32()
    n = c.count("asset rigid body", _ASSET_RB.size)
    bodies = []
    for _ in range(n):
        rid, x, y, z, qx, qy, qz, qw, err, params = c.unpack(_ASSET_RB)
        bodies.append(msg.AssetRigidBody(rid, (x, y, z), (qx, qy, qz, qw), err, params))
    n = c.count("asset marker", _ASSET_MARKER.size)
    markers = []
    for _ in range(n):
        mid, x, y, z, size, params, residual = c.unpack(_ASSET_MARKER)
        markers.append(msg.AssetMarker(mid, (x, y, z), size, params, residual))
    return msg.Asset(ident, tuple(bodies), tuple(markers))


def _block(c: Cursor, what: str, min_item_size: int, sized: bool, read: Callable[[int], _T]) -> _T:
    """A counted block: its count, its 4.1+ byte count, ``read(count)``, the size check."""
    n = c.count(what, min_item_size)
    block = Block(c, what, sized)
    items = read(n)
    block.close()
    return items


def _marker_sets(c: Cursor, n: int) -> tuple[msg.MarkerSet, ...]:
    return tuple(msg.MarkerSet(c.cstr(), c.vec3s(c.count("marker", 12))) for _ in range(n))


def _skeletons(c: Cursor, n: int, v: msg.Version) -> tuple[msg.Skeleton, ...]:
    items = []
    for _ in range(n):
        ident = c.i32()
        bones = c.count("skeleton rigid body", _rigid_body_min_size(v))
        items.append(msg.Skeleton(ident, _rigid_bodies(c, bones, v)))
    return tuple(items)


def _decode_frame(c: Cursor, v: msg.Version) -> msg.FrameOfData:
    """The body of a NAT_FRAMEOFDATA packet."""
    sized = v >= (4, 1)
    (frame_number,) = c.unpack(I32)
    marker_sets = _block(c, "marker set", 5, sized, lambda n: _marker_sets(c, n))
    unlabeled = _block(c, "unlabeled marker", 12, sized, c.vec3s)
    rb_size = _rigid_body_min_size(v)
    rigid_bodies = _block(c, "rigid body", rb_size, sized, lambda n: _rigid_bodies(c, n, v))
    skeletons: tuple[msg.Skeleton, ...] = ()
    if v >= (2, 1):
        skeletons = _block(c, "skeleton", 8, sized, lambda n: _skeletons(c, n, v))
    assets: tuple[msg.Asset, ...] = ()
    if v >= (4, 1):
        assets = _block(c, "asset", 12, sized, lambda n: tuple(_asset(c) for _ in range(n)))
    labeled: tuple[msg.LabeledMarker, ...] = ()
    if v >= (2, 3):
        labeled = _block(c, "labeled marker", 20, sized, lambda n: _labeled_markers(c, n, v))
    force_plates: tuple[msg.AnalogData, ...] = ()
    if v >= (2, 9):
        force_plates = _block(
            c, "force plate", 8, sized, lambda n: tuple(_analog(c, "force plate") for _ in range(n))
        )
    devices: tuple[msg.AnalogData, ...] = ()
    if v >= (2, 11):
        devices = _block(
            c, "device", 8, sized, lambda n: tuple(_analog(c, "device") for _ in range(n))
        )
    return msg.FrameOfData(
        frame_number=frame_number,
        rigid_bodies=rigid_bodies,
        marker_sets=marker_sets,
        unlabeled_markers=unlabeled,
        skeletons=skeletons,
        assets=assets,
        labeled_markers=labeled,
        force_plates=force_plates,
        devices=devices,
        **_frame_suffix(c, v),
    )


def _frame_suffix(c: Cursor, v: msg.Version) -> dict[str, Any]:
    """What follows a frame's blocks: latency, timecode, timestamps, params, end tag."""
    latency = c.f32() if v.major < 3 else 0.0
    timecode, timecode_sub = c.unpack(_U32X2)
    timestamp = c.unpack(_F64)[0] if v >= (2, 7) else c.f32()
    mid_exposure = data_received = transmit = 0
    if v.major >= 3:
        mid_exposure, data_received, transmit = c.unpack(_U64X3)
    precision_s = precision_frac = 0
    if v >= (4, 1):
        precision_s, precision_frac = c.unpack(_U32X2)
    params = c.u16()
    end_tag = c.i32()
    return {
        "timestamp_s": timestamp,
        "software_latency_s": latency,
        "timecode": timecode,
        "timecode_subframe": timecode_sub,
        "camera_mid_exposure_ticks": mid_exposure,
        "camera_data_received_ticks": data_received,
        "transmit_ticks": transmit,
        "precision_timestamp_s": precision_s,
        "precision_timestamp_frac": precision_frac,
        "params": params,
        "end_tag": end_tag,
    }


# ---------------------------------------------------------------- model definitions
def _names(c: Cursor, n: int) -> tuple[str, ...]:
    return tuple(c.cstr() for _ in range(n))


def _rigid_body_description(c: Cursor, v: msg.Version) -> msg.RigidBodyDescription:
    name = c.cstr()
    ident, parent, ox, oy, oz = c.unpack(_RB_DESC_HEAD)
    orientation = c.quat() if v >= (4, 2) else (0.0, 0.0, 0.0, 1.0)
    markers: tuple[msg.RigidBodyMarkerDescription, ...] = ()
    if v.major >= 3:
        n = c.count("rigid body marker", 16 + (1 if v.major >= 4 else 0))
        offsets = c.vec3s(n)
        labels = c.ints(n)
        names = _names(c, n) if v.major >= 4 else ("",) * n
        markers = tuple(
            msg.RigidBodyMarkerDescription(o, label, marker_name)
            for o, label, marker_name in zip(offsets, labels, names, strict=True)
        )
    return msg.RigidBodyDescription(name, ident, parent, (ox, oy, oz), markers, orientation)


def _skeleton_description(c: Cursor, v: msg.Version) -> msg.SkeletonDescription:
    name = c.cstr()
    ident = c.i32()
    n = c.count("skeleton bone", 21)
    return msg.SkeletonDescription(
        name, ident, tuple(_rigid_body_description(c, v) for _ in range(n))
    )


def _force_plate_description(c: Cursor, v: msg.Version) -> msg.ForcePlateDescription:
    if v.major < 3:
        raise NatNetDecodeError("force plate descriptions are decoded from NatNet 3.0 on only")
    ident = c.i32()
    serial = c.cstr()
    width, length, ox, oy, oz = c.unpack(_FP_DIMS)
    flat = c.unpack(_FP_MATRIX)
    matrix = tuple(tuple(flat[12 * row : 12 * row + 12]) for row in range(12))
    k = c.unpack(_FP_CORNERS)
    corners = ((k[0], k[1], k[2]), (k[3], k[4], k[5]), (k[6], k[7], k[8]), (k[9], k[10], k[11]))
    plate_type, channel_type = c.unpack(_FP_TYPES)
    channels = _names(c, c.count("force plate channel", 1))
    return msg.ForcePlateDescription(
        ident, serial, width, length, (ox, oy, oz), matrix, corners, plate_type, channel_type,
        channels,
    )  # fmt: skip


def _device_description(c: Cursor, v: msg.Version) -> msg.DeviceDescription:
    if v.major < 3:
        raise NatNetDecodeError("device descriptions are decoded from NatNet 3.0 on only")
    ident = c.i32()
    name = c.cstr()
    serial = c.cstr()
    device_type, channel_type = c.unpack(_FP_TYPES)
    channels = _names(c, c.count("device channel", 1))
    return msg.DeviceDescription(ident, name, serial, device_type, channel_type, channels)


def _camera_description(c: Cursor, v: msg.Version) -> msg.CameraDescription:
    name = c.cstr()
    return msg.CameraDescription(name, c.vec3(), c.quat())


def _asset_description(c: Cursor, v: msg.Version) -> msg.AssetDescription:
    name = c.cstr()
    asset_type = c.i32()
    ident = c.i32()
    n = c.count("asset rigid body", 21)
    bodies = tuple(_rigid_body_description(c, v) for _ in range(n))
    n = c.count("asset marker", 1 + _MARKER_DESC_TAIL.size)
    markers = []
    for _ in range(n):
        marker_name = c.cstr()
        mid, x, y, z, size, params = c.unpack(_MARKER_DESC_TAIL)
        markers.append(msg.MarkerDescription(marker_name, mid, (x, y, z), size, params))
    return msg.AssetDescription(name, asset_type, ident, bodies, tuple(markers))


def _marker_set_description(c: Cursor, v: msg.Version) -> msg.MarkerSetDescription:
    name = c.cstr()
    return msg.MarkerSetDescription(name, _names(c, c.count("marker name", 1)))


_DESCRIPTION_DECODERS: dict[int, Callable[[Cursor, msg.Version], msg.DataDescription]] = {
    msg.DataDescriptionType.MARKER_SET: _marker_set_description,
    msg.DataDescriptionType.RIGID_BODY: _rigid_body_description,
    msg.DataDescriptionType.SKELETON: _skeleton_description,
    msg.DataDescriptionType.FORCE_PLATE: _force_plate_description,
    msg.DataDescriptionType.DEVICE: _device_description,
    msg.DataDescriptionType.CAMERA: _camera_description,
    msg.DataDescriptionType.ASSET: _asset_description,
}


def _decode_model_definitions(c: Cursor, v: msg.Version) -> msg.ModelDefinitions:
    """The body of a NAT_MODELDEF packet."""
    sized = v >= (4, 1)
    n = c.count("dataset", 8 if sized else 4)
    datasets: list[msg.DataDescription] = []
    for _ in range(n):
        kind = c.i32()
        block = Block(c, f"dataset type {kind}", sized)
        decoder = _DESCRIPTION_DECODERS.get(kind)
        if decoder is None:
            if not sized:
                raise NatNetDecodeError(f"unknown dataset type {kind} in model definitions")
            start = c.take(block.size)
            datasets.append(msg.UnknownDescription(kind, c.buf[start : start + block.size]))
        else:
            datasets.append(decoder(c, v))
        block.close()
    return msg.ModelDefinitions(tuple(datasets))


# ---------------------------------------------------------------- command channel
def _sender(buf: bytes, start: int, end: int) -> tuple[str, msg.Version, msg.Version]:
    size = end - start
    if size < SENDER_SIZE:
        return tail_str(buf, start, end), msg.Version(0), msg.Version(0)
    name = fixed_str(buf, start, NAME_FIELD)
    app = msg.Version(*_VERSION.unpack_from(buf, start + NAME_FIELD))
    natnet = msg.Version(*_VERSION.unpack_from(buf, start + NAME_FIELD + 4))
    if natnet == msg.Version(0) and size >= SENDER_SIZE + 5 and buf[start + SENDER_SIZE] == 0:
        # NatNet 4.x sample clients ("Ping") put the requested version one byte later.
        natnet = msg.Version(*_VERSION.unpack_from(buf, start + SENDER_SIZE + 1))
    return name, app, natnet


def _server_info(buf: bytes, start: int, end: int) -> msg.ServerInfo:
    if end - start < SENDER_SIZE:
        raise NatNetDecodeError(
            f"server info body is {end - start} bytes, at least {SENDER_SIZE} expected"
        )
    name = fixed_str(buf, start, NAME_FIELD)
    app = msg.Version(*_VERSION.unpack_from(buf, start + NAME_FIELD))
    natnet = msg.Version(*_VERSION.unpack_from(buf, start + NAME_FIELD + 4))
    connection = None
    tail = end - start - SENDER_SIZE
    if tail >= _CONNECTION.size:
        freq, port, multicast, a, b, c, d = _CONNECTION.unpack_from(buf, start + SENDER_SIZE)
        connection = msg.ConnectionInfo(freq, port, bool(multicast), f"{a}.{b}.{c}.{d}")
    elif tail != 0:
        raise NatNetDecodeError(
            f"server info has {tail} bytes after the sender block; 0 or {_CONNECTION.size} expected"
        )
    return msg.ServerInfo(name, app, natnet, connection)


def _need(buf: bytes, start: int, end: int, size: int, what: str) -> None:
    if end - start < size:
        raise NatNetDecodeError(f"{what} body is {end - start} bytes, {size} expected")


def decode_packet(data: bytes | bytearray | memoryview, version: msg.VersionLike) -> msg.Message:
    """Decode one NatNet packet (a whole UDP payload) into its typed message.

    ``version`` is the NatNet bitstream version the server streams (from its
    :class:`ServerInfo`); it matters for frames and model definitions only. Raises
    :class:`NatNetDecodeError` for anything malformed, truncated or of an unsupported
    version, and never another exception.
    """
    try:
        v = msg.as_version(version)
    except ConfigError as exc:
        raise NatNetDecodeError(str(exc)) from None
    if not msg.is_supported(v):
        raise NatNetDecodeError(
            f"unsupported NatNet version {v} (supported: {msg.SUPPORTED_VERSIONS})"
        )
    buf = data if isinstance(data, bytes) else bytes(data)
    if len(buf) < HEADER.size:
        raise NatNetDecodeError(f"packet of {len(buf)} bytes is shorter than the 4-byte header")
    message_id, length = HEADER.unpack_from(buf, 0)
    end = HEADER.size + length
    if len(buf) < end:
        raise NatNetDecodeError(
            f"truncated packet: header declares {length} body bytes, {len(buf) - 4} present"
        )
    try:
        return _decode_body(message_id, buf, end, v)
    except NatNetDecodeError as exc:
        name = _message_name(message_id)
        raise NatNetDecodeError(f"bad {name} packet (NatNet {v}): {exc}") from None
    except (struct.error, ValueError, IndexError, OverflowError) as exc:  # defensive
        name = _message_name(message_id)
        raise NatNetDecodeError(f"bad {name} packet (NatNet {v}): {exc}") from None


def _message_name(message_id: int) -> str:
    try:
        return f"NAT_{msg.MessageId(message_id).name}"
    except ValueError:
        return f"message id {message_id}"


def _decode_body(message_id: int, buf: bytes, end: int, v: msg.Version) -> msg.Message:
    start = HEADER.size
    if message_id == msg.MessageId.FRAMEOFDATA:
        cursor = Cursor(buf, start, end)
        frame = _decode_frame(cursor, v)
        _no_leftovers(cursor, "frame")
        return frame
    if message_id == msg.MessageId.MODELDEF:
        cursor = Cursor(buf, start, end)
        defs = _decode_model_definitions(cursor, v)
        _no_leftovers(cursor, "model definitions")
        return defs
    if message_id == msg.MessageId.SERVERINFO:
        return _server_info(buf, start, end)
    if message_id == msg.MessageId.CONNECT:
        return msg.ConnectRequest(*_sender(buf, start, end))
    if message_id == msg.MessageId.DISCOVERY:
        return msg.DiscoveryRequest(*_sender(buf, start, end))
    if message_id == msg.MessageId.REQUEST:
        return msg.Request(tail_str(buf, start, end))
    if message_id == msg.MessageId.RESPONSE:
        if end - start == 4:
            return msg.Response(code=I32.unpack_from(buf, start)[0])
        return msg.Response(text=tail_str(buf, start, end))
    if message_id == msg.MessageId.MESSAGESTRING:
        return msg.MessageString(tail_str(buf, start, end))
    if message_id == msg.MessageId.ECHOREQUEST:
        _need(buf, start, end, 8, "echo request")
        return msg.EchoRequest(_U64.unpack_from(buf, start)[0])
    if message_id == msg.MessageId.ECHORESPONSE:
        _need(buf, start, end, 16, "echo response")
        return msg.EchoResponse(*_U64X2.unpack_from(buf, start))
    empty = _EMPTY_MESSAGES.get(message_id)
    if empty is not None:
        return empty
    raise NatNetDecodeError(f"unknown message id {message_id}")


def _no_leftovers(cursor: Cursor, what: str) -> None:
    if cursor.left:
        raise NatNetDecodeError(
            f"{cursor.left} bytes left after the end of the {what} (wrong NatNet version?)"
        )


_EMPTY_MESSAGES: dict[int, msg.Message] = {
    msg.MessageId.REQUEST_MODELDEF: msg.RequestModelDefinitions(),
    msg.MessageId.REQUEST_FRAMEOFDATA: msg.RequestFrameOfData(),
    msg.MessageId.DISCONNECT: msg.Disconnect(),
    msg.MessageId.KEEPALIVE: msg.KeepAlive(),
    msg.MessageId.DISCONNECTBYTIMEOUT: msg.DisconnectByTimeout(),
    msg.MessageId.UNRECOGNIZED_REQUEST: msg.UnrecognizedRequest(),
    msg.UNRECOGNIZED_REQUEST_ALT_ID: msg.UnrecognizedRequest(),
}


def peek_message_id(data: bytes | bytearray | memoryview) -> int | None:
    """The message id of a packet without decoding it (None when under 4 bytes)."""
    if len(data) < HEADER.size:
        return None
    message_id: int = HEADER.unpack_from(data, 0)[0]
    return message_id

"""Encoding NatNet packets: the exact mirror of :mod:`.decode`, for every message type.

``decode_packet(encode_packet(m, v), v) == m`` for any message whose floats are
float32-representable (others come back rounded to float32), and re-encoding a decoded
packet gives the same bytes (the padding after the name of a 256-byte name field aside,
which is written as zeros). Values out of their field's range raise
:class:`~mantagrid.errors.NatNetEncodeError`.
"""

from __future__ import annotations

import socket
import struct
from collections.abc import Callable, Sequence
from typing import Any

from mantagrid.errors import ConfigError, NatNetEncodeError
from mantagrid.mocap.natnet import messages as msg
from mantagrid.mocap.natnet.wire import HEADER, NAME_FIELD

MAX_BODY = 0xFFFF
"""The body length is a uint16: no NatNet packet body can be longer."""

_RB_3 = struct.Struct("<i3f4ffH")
_RB_HEAD = struct.Struct("<i3f4f")
_LABELED_3 = struct.Struct("<i3ffHf")
_LABELED_26 = struct.Struct("<i3ffH")
_LABELED_23 = struct.Struct("<i3ff")
_ASSET_MARKER = struct.Struct("<i3ffHf")


def _i32(value: int) -> bytes:
    return struct.pack("<i", value)


def _cstr(text: str) -> bytes:
    raw = text.encode("utf-8", "surrogateescape")
    if b"\0" in raw:
        raise NatNetEncodeError(f"string {text!r} contains a NUL byte")
    return raw + b"\0"


def _fixed_str(text: str, size: int = NAME_FIELD) -> bytes:
    raw = text.encode("utf-8", "surrogateescape")
    if len(raw) >= size or b"\0" in raw:
        raise NatNetEncodeError(f"name {text!r} must be under {size} bytes, without NUL")
    return raw.ljust(size, b"\0")


def _version(version: msg.Version) -> bytes:
    return struct.pack("<4B", *version)


def _vec3s(points: Sequence[Sequence[float]]) -> bytes:
    return struct.pack(f"<{3 * len(points)}f", *(x for point in points for x in point))


def _sized(parts: list[bytes], count: int, body: bytes, sized: bool) -> None:
    """Append a block: its count, (4.1+) its byte count, its items."""
    parts.append(_i32(count))
    if sized:
        parts.append(_i32(len(body)))
    parts.append(body)


# ---------------------------------------------------------------- frame of data
def _rigid_body(body: msg.RigidBodyPose, v: msg.Version) -> bytes:
    params = (body.extra_params & 0xFFFE) | (1 if body.valid else 0)
    if v.major >= 3:
        return _RB_3.pack(body.id, *body.position, *body.quaternion_xyzw, body.mean_error, params)
    parts = [_RB_HEAD.pack(body.id, *body.position, *body.quaternion_xyzw)]
    parts.append(_i32(len(body.markers)))
    parts.append(_vec3s([m.position for m in body.markers]))
    parts.append(struct.pack(f"<{len(body.markers)}i", *(m.id for m in body.markers)))
    parts.append(struct.pack(f"<{len(body.markers)}f", *(m.size for m in body.markers)))
    parts.append(struct.pack("<f", body.mean_error))
    if v >= (2, 6):
        parts.append(struct.pack("<H", params))
    return b"".join(parts)


def _rigid_bodies(bodies: Sequence[msg.RigidBodyPose], v: msg.Version) -> bytes:
    return b"".join(_rigid_body(body, v) for body in bodies)


def _labeled(marker: msg.LabeledMarker, v: msg.Version) -> bytes:
    if v.major >= 3:
        return _LABELED_3.pack(
            marker.id, *marker.position, marker.size, marker.params, marker.residual
        )
    if v >= (2, 6):
        return _LABELED_26.pack(marker.id, *marker.position, marker.size, marker.params)
    return _LABELED_23.pack(marker.id, *marker.position, marker.size)


def _analog(item: msg.AnalogData) -> bytes:
    parts = [_i32(item.id), _i32(len(item.channels))]
    for channel in item.channels:
        parts.append(_i32(len(channel)))
        parts.append(struct.pack(f"<{len(channel)}f", *channel))
    return b"".join(parts)


def _asset(asset: msg.Asset) -> bytes:
    parts = [_i32(asset.id), _i32(len(asset.rigid_bodies))]
    for body in asset.rigid_bodies:
        parts.append(
            _RB_3.pack(body.id, *body.position, *body.quaternion_xyzw, body.mean_error, body.params)
        )
    parts.append(_i32(len(asset.markers)))
    for marker in asset.markers:
        parts.append(
            _ASSET_MARKER.pack(
                marker.id, *marker.position, marker.size, marker.params, marker.residual
            )
        )
    return b"".join(parts)


def encode_frame_body(frame: msg.FrameOfData, v: msg.Version) -> bytes:
    """The body of a NAT_FRAMEOFDATA packet."""
    sized = v >= (4, 1)
    parts = [_i32(frame.frame_number)]
    marker_sets = b"".join(_cstr(s.name) + _i32(len(s.positions)) + _vec3s(s.positions)
                           for s in frame.marker_sets)  # fmt: skip
    _sized(parts, len(frame.marker_sets), marker_sets, sized)
    _sized(parts, len(frame.unlabeled_markers), _vec3s(frame.unlabeled_markers), sized)
    _sized(parts, len(frame.rigid_bodies), _rigid_bodies(frame.rigid_bodies, v), sized)
    if v >= (2, 1):
        skeletons = b"".join(
            _i32(s.id) + _i32(len(s.rigid_bodies)) + _rigid_bodies(s.rigid_bodies, v)
            for s in frame.skeletons
        )
        _sized(parts, len(frame.skeletons), skeletons, sized)
    elif frame.skeletons:
        raise NatNetEncodeError(f"NatNet {v} frames carry no skeletons (2.1+)")
    if v >= (4, 1):
        _sized(parts, len(frame.assets), b"".join(_asset(a) for a in frame.assets), sized)
    elif frame.assets:
        raise NatNetEncodeError(f"NatNet {v} frames carry no assets (4.1+)")
    if v >= (2, 3):
        labeled = b"".join(_labeled(m, v) for m in frame.labeled_markers)
        _sized(parts, len(frame.labeled_markers), labeled, sized)
    elif frame.labeled_markers:
        raise NatNetEncodeError(f"NatNet {v} frames carry no labeled markers (2.3+)")
    if v >= (2, 9):
        plates = b"".join(_analog(p) for p in frame.force_plates)
        _sized(parts, len(frame.force_plates), plates, sized)
    elif frame.force_plates:
        raise NatNetEncodeError(f"NatNet {v} frames carry no force plates (2.9+)")
    if v >= (2, 11):
        _sized(parts, len(frame.devices), b"".join(_analog(d) for d in frame.devices), sized)
    elif frame.devices:
        raise NatNetEncodeError(f"NatNet {v} frames carry no devices (2.11+)")
    if v.major < 3:
        parts.append(struct.pack("<f", frame.software_latency_s))
    parts.append(struct.pack("<II", frame.timecode, frame.timecode_subframe))
    parts.append(struct.pack("<d" if v >= (2, 7) else "<f", frame.timestamp_s))
    if v.major >= 3:
        parts.append(
            struct.pack(
                "<QQQ",
                frame.camera_mid_exposure_ticks,
                frame.camera_data_received_ticks,
                frame.transmit_ticks,
            )
        )
    if v >= (4, 1):
        parts.append(
            struct.pack("<II", frame.precision_timestamp_s, frame.precision_timestamp_frac)
        )
    parts.append(struct.pack("<Hi", frame.params, frame.end_tag))
    return b"".join(parts)


# ---------------------------------------------------------------- model definitions
def _rigid_body_description(d: msg.RigidBodyDescription, v: msg.Version) -> bytes:
    parts = [_cstr(d.name), struct.pack("<ii3f", d.id, d.parent_id, *d.offset)]
    if v >= (4, 2):
        parts.append(struct.pack("<4f", *d.orientation_xyzw))
    if v.major >= 3:
        parts.append(_i32(len(d.markers)))
        parts.append(_vec3s([m.offset for m in d.markers]))
        parts.append(struct.pack(f"<{len(d.markers)}i", *(m.active_label for m in d.markers)))
        if v.major >= 4:
            parts.extend(_cstr(m.name) for m in d.markers)
    return b"".join(parts)


def _skeleton_description(d: msg.SkeletonDescription, v: msg.Version) -> bytes:
    bones = b"".join(_rigid_body_description(b, v) for b in d.rigid_bodies)
    return _cstr(d.name) + _i32(d.id) + _i32(len(d.rigid_bodies)) + bones


def _names(names: Sequence[str]) -> bytes:
    return _i32(len(names)) + b"".join(_cstr(name) for name in names)


def _force_plate_description(d: msg.ForcePlateDescription, v: msg.Version) -> bytes:
    if v.major < 3:
        raise NatNetEncodeError("force plate descriptions are encoded for NatNet 3.0+ only")
    matrix = [x for row in d.calibration_matrix for x in row]
    if len(d.calibration_matrix) != 12 or len(matrix) != 144:
        raise NatNetEncodeError("a force plate calibration matrix is 12 rows of 12 floats")
    return b"".join(
        [
            _i32(d.id),
            _cstr(d.serial_number),
            struct.pack("<ff3f", d.width, d.length, *d.origin),
            struct.pack("<144f", *matrix),
            _vec3s(d.corners),
            struct.pack("<ii", d.plate_type, d.channel_data_type),
            _names(d.channel_names),
        ]
    )


def _device_description(d: msg.DeviceDescription, v: msg.Version) -> bytes:
    if v.major < 3:
        raise NatNetEncodeError("device descriptions are encoded for NatNet 3.0+ only")
    return b"".join(
        [
            _i32(d.id),
            _cstr(d.name),
            _cstr(d.serial_number),
            struct.pack("<ii", d.device_type, d.channel_data_type),
            _names(d.channel_names),
        ]
    )


def _camera_description(d: msg.CameraDescription, v: msg.Version) -> bytes:
    return _cstr(d.name) + struct.pack("<3f4f", *d.position, *d.orientation_xyzw)


def _asset_description(d: msg.AssetDescription, v: msg.Version) -> bytes:
    parts = [_cstr(d.name), struct.pack("<iii", d.asset_type, d.id, len(d.rigid_bodies))]
    parts.extend(_rigid_body_description(b, v) for b in d.rigid_bodies)
    parts.append(_i32(len(d.markers)))
    for m in d.markers:
        parts.append(_cstr(m.name) + struct.pack("<i3ffH", m.id, *m.position, m.size, m.params))
    return b"".join(parts)


def _marker_set_description(d: msg.MarkerSetDescription, v: msg.Version) -> bytes:
    return _cstr(d.name) + _names(d.marker_names)


_DESCRIPTION_ENCODERS: dict[type[Any], tuple[int, Callable[[Any, msg.Version], bytes]]] = {
    msg.MarkerSetDescription: (msg.DataDescriptionType.MARKER_SET, _marker_set_description),
    msg.RigidBodyDescription: (msg.DataDescriptionType.RIGID_BODY, _rigid_body_description),
    msg.SkeletonDescription: (msg.DataDescriptionType.SKELETON, _skeleton_description),
    msg.ForcePlateDescription: (msg.DataDescriptionType.FORCE_PLATE, _force_plate_description),
    msg.DeviceDescription: (msg.DataDescriptionType.DEVICE, _device_description),
    msg.CameraDescription: (msg.DataDescriptionType.CAMERA, _camera_description),
    msg.AssetDescription: (msg.DataDescriptionType.ASSET, _asset_description),
}


def _dataset(d: msg.DataDescription, v: msg.Version) -> tuple[int, bytes]:
    if isinstance(d, msg.UnknownDescription):
        if v < (4, 1):
            raise NatNetEncodeError(f"an unknown dataset (type {d.type}) needs NatNet 4.1+")
        return d.type, d.raw
    kind, encoder = _DESCRIPTION_ENCODERS[type(d)]
    return kind, encoder(d, v)


def encode_model_definitions_body(defs: msg.ModelDefinitions, v: msg.Version) -> bytes:
    """The body of a NAT_MODELDEF packet."""
    parts = [_i32(len(defs.datasets))]
    for dataset in defs.datasets:
        kind, body = _dataset(dataset, v)
        parts.append(_i32(kind))
        if v >= (4, 1):
            parts.append(_i32(len(body)))
        parts.append(body)
    return b"".join(parts)


# ---------------------------------------------------------------- command channel
def _sender_body(m: msg.ConnectRequest | msg.DiscoveryRequest, v: msg.Version) -> bytes:
    return _fixed_str(m.app_name) + _version(m.app_version) + _version(m.natnet_version)


def _server_info_body(m: msg.ServerInfo, v: msg.Version) -> bytes:
    body = _fixed_str(m.app_name) + _version(m.app_version) + _version(m.natnet_version)
    if m.connection is not None:
        c = m.connection
        try:
            group = socket.inet_aton(c.multicast_group)
        except OSError:
            raise NatNetEncodeError(f"bad multicast group {c.multicast_group!r}") from None
        body += struct.pack("<QHB", c.clock_frequency_hz, c.data_port, int(c.is_multicast))
        body += group
    return body


def _response_body(m: msg.Response, v: msg.Version) -> bytes:
    if (m.code is None) == (m.text is None):
        raise NatNetEncodeError("a Response carries either a code or a text, not both")
    if m.code is not None:
        return _i32(m.code)
    body = _cstr(m.text or "")
    if len(body) == 4:
        raise NatNetEncodeError("a 3-character text response would read back as a code")
    return body


def _empty(m: msg.Message, v: msg.Version) -> bytes:
    return b""


_ENCODERS: dict[type[Any], tuple[int, Callable[[Any, msg.Version], bytes]]] = {
    msg.ConnectRequest: (msg.MessageId.CONNECT, _sender_body),
    msg.DiscoveryRequest: (msg.MessageId.DISCOVERY, _sender_body),
    msg.ServerInfo: (msg.MessageId.SERVERINFO, _server_info_body),
    msg.Request: (msg.MessageId.REQUEST, lambda m, v: _cstr(m.command)),
    msg.Response: (msg.MessageId.RESPONSE, _response_body),
    msg.RequestModelDefinitions: (msg.MessageId.REQUEST_MODELDEF, _empty),
    msg.ModelDefinitions: (msg.MessageId.MODELDEF, encode_model_definitions_body),
    msg.RequestFrameOfData: (msg.MessageId.REQUEST_FRAMEOFDATA, _empty),
    msg.FrameOfData: (msg.MessageId.FRAMEOFDATA, encode_frame_body),
    msg.MessageString: (msg.MessageId.MESSAGESTRING, lambda m, v: _cstr(m.text)),
    msg.Disconnect: (msg.MessageId.DISCONNECT, _empty),
    msg.KeepAlive: (msg.MessageId.KEEPALIVE, _empty),
    msg.DisconnectByTimeout: (msg.MessageId.DISCONNECTBYTIMEOUT, _empty),
    msg.EchoRequest: (msg.MessageId.ECHOREQUEST, lambda m, v: struct.pack("<Q", m.timestamp)),
    msg.EchoResponse: (
        msg.MessageId.ECHORESPONSE,
        lambda m, v: struct.pack("<QQ", m.request_timestamp, m.received_ticks),
    ),
    msg.UnrecognizedRequest: (msg.MessageId.UNRECOGNIZED_REQUEST, _empty),
}


def _make_encoder(message_type: type[Any]) -> Callable[[Any, msg.VersionLike], bytes]:
    def encoder(message: Any, version: msg.VersionLike) -> bytes:
        if not isinstance(message, message_type):
            raise NatNetEncodeError(
                f"this encoder takes a {message_type.__name__}, not {type(message).__name__}"
            )
        return encode_packet(message, version)

    encoder.__name__ = f"encode_{message_type.__name__}"
    encoder.__doc__ = f"Encode a :class:`{message_type.__name__}` as a whole NatNet packet."
    return encoder


ENCODERS: dict[type[Any], Callable[[Any, msg.VersionLike], bytes]] = {
    message_type: _make_encoder(message_type) for message_type in _ENCODERS
}
"""Message class -> function ``(message, version) -> packet bytes``, one per message type."""


def encode_packet(message: msg.Message, version: msg.VersionLike) -> bytes:
    """One whole NatNet packet (header and body) for ``message`` in bitstream ``version``."""
    try:
        v = msg.as_version(version)
    except ConfigError as exc:
        raise NatNetEncodeError(str(exc)) from None
    if not msg.is_supported(v):
        raise NatNetEncodeError(
            f"unsupported NatNet version {v} (supported: {msg.SUPPORTED_VERSIONS})"
        )
    entry = _ENCODERS.get(type(message))
    if entry is None:
        raise NatNetEncodeError(f"no NatNet encoder for {type(message).__name__}")
    message_id, encoder = entry
    try:
        body = encoder(message, v)
    except NatNetEncodeError:
        raise
    except (struct.error, OverflowError, TypeError, ValueError) as exc:
        raise NatNetEncodeError(f"cannot encode {type(message).__name__}: {exc}") from None
    if len(body) > MAX_BODY:
        raise NatNetEncodeError(
            f"{type(message).__name__} body of {len(body)} bytes exceeds the {MAX_BODY}-byte "
            "NatNet limit"
        )
    return HEADER.pack(message_id, len(body)) + body

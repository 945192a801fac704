"""NatNet message ids, versions and the typed messages (plain frozen dataclasses).

Positions are in the mocap's own frame and units (Motive: metres, Y up); quaternions are
``(qx, qy, qz, qw)`` as on the wire. Floats travel as float32, so a message built from
values that are not float32-representable comes back rounded to float32 after a round trip.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass
from typing import NamedTuple, TypeAlias

from mantagrid.errors import ConfigError

Vec3: TypeAlias = tuple[float, float, float]
Quat: TypeAlias = tuple[float, float, float, float]


class MessageId(enum.IntEnum):
    """Message ids (the first uint16 of every NatNet packet), as in NatNetTypes.h."""

    CONNECT = 0
    SERVERINFO = 1
    REQUEST = 2
    RESPONSE = 3
    REQUEST_MODELDEF = 4
    MODELDEF = 5
    REQUEST_FRAMEOFDATA = 6
    FRAMEOFDATA = 7
    MESSAGESTRING = 8
    DISCONNECT = 9
    KEEPALIVE = 10
    DISCONNECTBYTIMEOUT = 11
    ECHOREQUEST = 12
    ECHORESPONSE = 13
    DISCOVERY = 14
    UNRECOGNIZED_REQUEST = 100


UNRECOGNIZED_REQUEST_ALT_ID = 0x100
"""Some third-party code sends NAT_UNRECOGNIZED_REQUEST as 0x100; it decodes too."""


class DataDescriptionType(enum.IntEnum):
    """Dataset types inside a NAT_MODELDEF packet."""

    MARKER_SET = 0
    RIGID_BODY = 1
    SKELETON = 2
    FORCE_PLATE = 3
    DEVICE = 4
    CAMERA = 5
    ASSET = 6


class Version(NamedTuple):
    """A four-part version (major, minor, build, revision); compares like a tuple."""

    major: int
    minor: int = 0
    build: int = 0
    revision: int = 0

    def __str__(self) -> str:
        if self.build == 0 and self.revision == 0:
            return f"{self.major}.{self.minor}"
        return f"{self.major}.{self.minor}.{self.build}.{self.revision}"

    @classmethod
    def parse(cls, text: str) -> Version:
        """``"3.0"``, ``"4.1.0.0"`` ...; :class:`ConfigError` on anything else."""
        parts = text.strip().split(".")
        try:
            numbers = [int(part) for part in parts]
        except ValueError:
            raise ConfigError(f"bad version {text!r}: expected MAJOR.MINOR, e.g. 3.0") from None
        if not 1 <= len(numbers) <= 4 or any(not 0 <= n <= 255 for n in numbers):
            raise ConfigError(f"bad version {text!r}: expected 1 to 4 numbers in 0..255")
        return cls(*numbers)


NO_VERSION = Version(0)
"""All zeros: what an unspecified version field holds."""

VersionLike: TypeAlias = "Version | tuple[int, ...] | str"

SUPPORTED_VERSIONS = "2.0 to 4.x"
"""The NatNet bitstream versions the decoder and the encoders handle."""


def as_version(version: VersionLike) -> Version:
    """Coerce ``"4.1"``, ``(4, 1)`` or a :class:`Version` to a :class:`Version`."""
    if isinstance(version, Version):
        return version
    if isinstance(version, str):
        return Version.parse(version)
    if (
        isinstance(version, tuple)
        and 1 <= len(version) <= 4
        and all(isinstance(n, int) and 0 <= n <= 255 for n in version)
    ):
        return Version(*version)
    raise ConfigError(f"bad NatNet version {version!r}: expected e.g. '3.0' or (4, 1)")


def is_supported(version: Version) -> bool:
    """True for the bitstream versions this package decodes and encodes (2.0 to 4.x)."""
    return 2 <= version.major <= 4


# ---------------------------------------------------------------- command channel messages
@dataclass(frozen=True, slots=True)
class ConnectRequest:
    """NAT_CONNECT: a client says hello (NatNetLib sends its sSender: name and versions)."""

    app_name: str = "mantagrid"
    app_version: Version = NO_VERSION
    natnet_version: Version = NO_VERSION


@dataclass(frozen=True, slots=True)
class DiscoveryRequest:
    """NAT_DISCOVERY: a broadcast looking for servers (same body as NAT_CONNECT)."""

    app_name: str = "mantagrid"
    app_version: Version = NO_VERSION
    natnet_version: Version = NO_VERSION


@dataclass(frozen=True, slots=True)
class ConnectionInfo:
    """The NatNet 3.0+ tail of NAT_SERVERINFO (sSender_Server)."""

    clock_frequency_hz: int
    """The server's high-resolution clock (ticks per second) used by frame timestamps."""
    data_port: int
    is_multicast: bool
    multicast_group: str
    """Dotted quad, meaningful when ``is_multicast``."""


@dataclass(frozen=True, slots=True)
class ServerInfo:
    """NAT_SERVERINFO: the server's name, its version and the NatNet version it streams."""

    app_name: str
    app_version: Version
    natnet_version: Version
    connection: ConnectionInfo | None = None
    """Present from NatNet 3.0 (Motive 2.x) on."""


@dataclass(frozen=True, slots=True)
class Request:
    """NAT_REQUEST: a text command such as ``"FrameRate"`` or ``"Bitstream,4.1"``."""

    command: str


@dataclass(frozen=True, slots=True)
class Response:
    """NAT_RESPONSE: a 4-byte result code, or a text answer (exactly one is set)."""

    code: int | None = None
    text: str | None = None

    @classmethod
    def from_float(cls, value: float) -> Response:
        """A 4-byte answer holding a float32 (how Motive answers ``FrameRate``)."""
        return cls(code=struct.unpack("<i", struct.pack("<f", value))[0])

    @property
    def code_as_float(self) -> float | None:
        """The 4-byte answer read as a float32 (None for a text answer)."""
        if self.code is None:
            return None
        value: float = struct.unpack("<f", struct.pack("<i", self.code))[0]
        return value


@dataclass(frozen=True, slots=True)
class RequestModelDefinitions:
    """NAT_REQUEST_MODELDEF (empty body)."""


@dataclass(frozen=True, slots=True)
class RequestFrameOfData:
    """NAT_REQUEST_FRAMEOFDATA (empty body): ask for the current frame on the command port."""


@dataclass(frozen=True, slots=True)
class MessageString:
    """NAT_MESSAGESTRING: free text from the server."""

    text: str


@dataclass(frozen=True, slots=True)
class Disconnect:
    """NAT_DISCONNECT (empty body)."""


@dataclass(frozen=True, slots=True)
class KeepAlive:
    """NAT_KEEPALIVE (empty body): unicast clients send it to keep the stream coming."""


@dataclass(frozen=True, slots=True)
class DisconnectByTimeout:
    """NAT_DISCONNECTBYTIMEOUT (empty body)."""


@dataclass(frozen=True, slots=True)
class EchoRequest:
    """NAT_ECHOREQUEST: the client's timestamp (any uint64, echoed back)."""

    timestamp: int


@dataclass(frozen=True, slots=True)
class EchoResponse:
    """NAT_ECHORESPONSE: the request's timestamp and the server's clock when it arrived."""

    request_timestamp: int
    received_ticks: int
    """Server high-resolution clock ticks (see :attr:`ConnectionInfo.clock_frequency_hz`)."""


@dataclass(frozen=True, slots=True)
class UnrecognizedRequest:
    """NAT_UNRECOGNIZED_REQUEST (empty body): the server did not understand a request."""


# ---------------------------------------------------------------- frame of data
@dataclass(frozen=True, slots=True)
class RigidBodyMarker:
    """A marker carried inside a rigid body (NatNet < 3.0 streams only)."""

    position: Vec3
    id: int = 0
    size: float = 0.0


@dataclass(frozen=True, slots=True)
class RigidBodyPose:
    """One rigid body in a frame (mocap frame, quaternion x, y, z, w)."""

    id: int
    position: Vec3
    quaternion_xyzw: Quat
    valid: bool = True
    """Bit 0 of the params (NatNet 2.6+): the body was tracked in this frame."""
    mean_error: float = 0.0
    """Mean marker error, metres (NatNet 2.0+)."""
    extra_params: int = 0
    """The params bits other than bit 0 (kept so that a re-encoded packet is identical)."""
    markers: tuple[RigidBodyMarker, ...] = ()
    """NatNet < 3.0 only (3.0+ sends marker offsets in the model definitions instead)."""


@dataclass(frozen=True, slots=True)
class MarkerSet:
    """A named marker set and its marker positions."""

    name: str
    positions: tuple[Vec3, ...] = ()


@dataclass(frozen=True, slots=True)
class Skeleton:
    """A skeleton: an id and its bones (rigid bodies)."""

    id: int
    rigid_bodies: tuple[RigidBodyPose, ...] = ()


@dataclass(frozen=True, slots=True)
class LabeledMarker:
    """A labeled marker (NatNet 2.3+); ``id`` packs the model id (high 16 bits)."""

    id: int
    position: Vec3
    size: float = 0.0
    params: int = 0
    """2.6+: bit 0 occluded, bit 1 point-cloud solved, bit 2 model solved (3.0+: more)."""
    residual: float = 0.0
    """3.0+: the marker's residual, metres as sent."""

    @property
    def model_id(self) -> int:
        return self.id >> 16

    @property
    def marker_id(self) -> int:
        return self.id & 0xFFFF

    @property
    def occluded(self) -> bool:
        return bool(self.params & 0x01)


@dataclass(frozen=True, slots=True)
class AssetRigidBody:
    """A rigid body inside an asset (NatNet 4.1+)."""

    id: int
    position: Vec3
    quaternion_xyzw: Quat
    mean_error: float = 0.0
    params: int = 0


@dataclass(frozen=True, slots=True)
class AssetMarker:
    """A marker inside an asset (NatNet 4.1+)."""

    id: int
    position: Vec3
    size: float = 0.0
    params: int = 0
    residual: float = 0.0


@dataclass(frozen=True, slots=True)
class Asset:
    """An asset (NatNet 4.1+, Motive 3.1+): its rigid bodies and markers."""

    id: int
    rigid_bodies: tuple[AssetRigidBody, ...] = ()
    markers: tuple[AssetMarker, ...] = ()


@dataclass(frozen=True, slots=True)
class AnalogData:
    """A force plate's or a device's samples: per channel, the samples of this frame."""

    id: int
    channels: tuple[tuple[float, ...], ...] = ()


@dataclass(frozen=True, slots=True)
class FrameOfData:
    """NAT_FRAMEOFDATA: one mocap frame."""

    frame_number: int
    timestamp_s: float = 0.0
    """Motive's timestamp of the frame (seconds since Motive started streaming)."""
    rigid_bodies: tuple[RigidBodyPose, ...] = ()
    marker_sets: tuple[MarkerSet, ...] = ()
    unlabeled_markers: tuple[Vec3, ...] = ()
    """The legacy "other markers" block."""
    skeletons: tuple[Skeleton, ...] = ()
    assets: tuple[Asset, ...] = ()
    labeled_markers: tuple[LabeledMarker, ...] = ()
    force_plates: tuple[AnalogData, ...] = ()
    devices: tuple[AnalogData, ...] = ()
    software_latency_s: float = 0.0
    """NatNet < 3.0 only."""
    timecode: int = 0
    timecode_subframe: int = 0
    camera_mid_exposure_ticks: int = 0
    """NatNet 3.0+: server clock ticks at the cameras' mid-exposure."""
    camera_data_received_ticks: int = 0
    transmit_ticks: int = 0
    precision_timestamp_s: int = 0
    """NatNet 4.1+: PTP seconds (0 when the server has none)."""
    precision_timestamp_frac: int = 0
    params: int = 0
    """Bit 0 recording, bit 1 tracked models changed, bit 2 bitstream version changed."""
    end_tag: int = 0
    """The end-of-data int32 (0 from Motive)."""

    @property
    def is_recording(self) -> bool:
        return bool(self.params & 0x01)

    @property
    def tracked_models_changed(self) -> bool:
        return bool(self.params & 0x02)

    def rigid_body(self, rigid_body_id: int) -> RigidBodyPose | None:
        """The rigid body with this id in the frame, or None."""
        for body in self.rigid_bodies:
            if body.id == rigid_body_id:
                return body
        return None


# ---------------------------------------------------------------- model definitions
@dataclass(frozen=True, slots=True)
class MarkerSetDescription:
    """A marker set: its name and its markers' names."""

    name: str
    marker_names: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class RigidBodyMarkerDescription:
    """A rigid body's marker: offset from the body (3.0+), active label, name (4.0+)."""

    offset: Vec3
    active_label: int = 0
    name: str = ""


@dataclass(frozen=True, slots=True)
class RigidBodyDescription:
    """A rigid body: name (2.0+), id, parent id (-1: none) and offset from the parent."""

    name: str
    id: int
    parent_id: int = -1
    offset: Vec3 = (0.0, 0.0, 0.0)
    markers: tuple[RigidBodyMarkerDescription, ...] = ()
    """3.0+."""
    orientation_xyzw: Quat = (0.0, 0.0, 0.0, 1.0)
    """4.2+ only."""


@dataclass(frozen=True, slots=True)
class SkeletonDescription:
    """A skeleton: name, id and its bones."""

    name: str
    id: int
    rigid_bodies: tuple[RigidBodyDescription, ...] = ()


@dataclass(frozen=True, slots=True)
class ForcePlateDescription:
    """A force plate (decoded for NatNet 3.0+)."""

    id: int
    serial_number: str
    width: float
    length: float
    origin: Vec3
    calibration_matrix: tuple[tuple[float, ...], ...]
    """12 rows of 12 floats."""
    corners: tuple[Vec3, Vec3, Vec3, Vec3]
    plate_type: int
    channel_data_type: int
    channel_names: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class DeviceDescription:
    """A peripheral device such as a NI-DAQ (decoded for NatNet 3.0+)."""

    id: int
    name: str
    serial_number: str
    device_type: int
    channel_data_type: int
    channel_names: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class CameraDescription:
    """A camera: name, position, orientation."""

    name: str
    position: Vec3
    orientation_xyzw: Quat


@dataclass(frozen=True, slots=True)
class MarkerDescription:
    """A marker of an asset description."""

    name: str
    id: int
    position: Vec3
    size: float = 0.0
    params: int = 0


@dataclass(frozen=True, slots=True)
class AssetDescription:
    """An asset (NatNet 4.1+): name, type, id, its rigid bodies and markers."""

    name: str
    asset_type: int
    id: int
    rigid_bodies: tuple[RigidBodyDescription, ...] = ()
    markers: tuple[MarkerDescription, ...] = ()


@dataclass(frozen=True, slots=True)
class UnknownDescription:
    """A dataset of a type this package does not know (skipped by its size, NatNet 4.1+)."""

    type: int
    raw: bytes


DataDescription: TypeAlias = (
    MarkerSetDescription
    | RigidBodyDescription
    | SkeletonDescription
    | ForcePlateDescription
    | DeviceDescription
    | CameraDescription
    | AssetDescription
    | UnknownDescription
)


@dataclass(frozen=True, slots=True)
class ModelDefinitions:
    """NAT_MODELDEF: the datasets in the order the server sent them."""

    datasets: tuple[DataDescription, ...] = ()

    @property
    def rigid_bodies(self) -> tuple[RigidBodyDescription, ...]:
        return tuple(d for d in self.datasets if isinstance(d, RigidBodyDescription))

    @property
    def marker_sets(self) -> tuple[MarkerSetDescription, ...]:
        return tuple(d for d in self.datasets if isinstance(d, MarkerSetDescription))

    @property
    def skeletons(self) -> tuple[SkeletonDescription, ...]:
        return tuple(d for d in self.datasets if isinstance(d, SkeletonDescription))

    def rigid_body_names(self) -> dict[int, str]:
        """Rigid body id -> name."""
        return {d.id: d.name for d in self.rigid_bodies}


Message: TypeAlias = (
    ConnectRequest
    | DiscoveryRequest
    | ServerInfo
    | Request
    | Response
    | RequestModelDefinitions
    | ModelDefinitions
    | RequestFrameOfData
    | FrameOfData
    | MessageString
    | Disconnect
    | KeepAlive
    | DisconnectByTimeout
    | EchoRequest
    | EchoResponse
    | UnrecognizedRequest
)

# fmt: off
__all__ = [
    "NO_VERSION", "SUPPORTED_VERSIONS", "UNRECOGNIZED_REQUEST_ALT_ID", "AnalogData",
    "Asset", "AssetDescription", "AssetMarker", "AssetRigidBody", "CameraDescription",
    "ConnectRequest", "ConnectionInfo", "DataDescription", "DataDescriptionType",
    "DeviceDescription", "Disconnect", "DisconnectByTimeout", "DiscoveryRequest",
    "EchoRequest", "EchoResponse", "ForcePlateDescription", "FrameOfData", "KeepAlive",
    "LabeledMarker", "MarkerDescription", "MarkerSet", "MarkerSetDescription", "Message",
    "MessageId", "MessageString", "ModelDefinitions", "Quat", "Request",
    "RequestFrameOfData", "RequestModelDefinitions", "Response", "RigidBodyDescription",
    "RigidBodyMarker", "RigidBodyMarkerDescription", "RigidBodyPose", "ServerInfo",
    "Skeleton", "SkeletonDescription", "UnknownDescription", "UnrecognizedRequest", "Vec3",
    "Version", "VersionLike", "as_version", "is_supported",
]
# fmt: on

"""NatNet decoding against real Motive 2.1 traffic, round trips, truncation, captures."""

from __future__ import annotations

import itertools
import re
import struct
from pathlib import Path

import pytest

from mantagrid.errors import (
    CaptureFileError,
    HardwareError,
    MantagridError,
    NatNetDecodeError,
    NatNetEncodeError,
    NatNetError,
    NatNetLinkError,
)
from mantagrid.mocap.natnet.pcap import is_capture_file, read_udp, udp_datagrams
from mantagrid.mocap.natnet.protocol import (
    ENCODERS,
    AnalogData,
    Asset,
    AssetDescription,
    AssetMarker,
    AssetRigidBody,
    CameraDescription,
    ConnectionInfo,
    ConnectRequest,
    DeviceDescription,
    Disconnect,
    DisconnectByTimeout,
    DiscoveryRequest,
    EchoRequest,
    EchoResponse,
    ForcePlateDescription,
    FrameOfData,
    KeepAlive,
    LabeledMarker,
    MarkerDescription,
    MarkerSet,
    MarkerSetDescription,
    Message,
    MessageId,
    MessageString,
    ModelDefinitions,
    Request,
    RequestFrameOfData,
    RequestModelDefinitions,
    Response,
    RigidBodyDescription,
    RigidBodyMarker,
    RigidBodyMarkerDescription,
    RigidBodyPose,
    ServerInfo,
    Skeleton,
    SkeletonDescription,
    UnknownDescription,
    UnrecognizedRequest,
    Version,
    decode_packet,
    encode_packet,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "natnet-motive-2.1"
V30 = Version(3, 0)


def payload(name: str) -> bytes:
    return (DATA / name).read_bytes()


@pytest.fixture(scope="module")
def capture() -> list[bytes]:
    return [d.payload for d in read_udp(DATA / "traffic.pcapng")]


@pytest.fixture(scope="module")
def frames(capture: list[bytes]) -> dict[int, FrameOfData]:
    out = {}
    for packet in capture:
        if packet[0] == MessageId.FRAMEOFDATA:
            frame = decode_packet(packet, V30)
            assert isinstance(frame, FrameOfData)
            out[frame.frame_number] = frame
    return out


def test_the_natnet_errors_are_the_library_s_own_not_hardware_errors() -> None:
    for error in (NatNetDecodeError, NatNetEncodeError, CaptureFileError, NatNetLinkError):
        assert issubclass(error, NatNetError) and issubclass(error, MantagridError)
        assert not issubclass(error, HardwareError)
    for error in (NatNetDecodeError, NatNetEncodeError, CaptureFileError):
        assert issubclass(error, ValueError)


# ---------------------------------------------------------------- the real packets
@pytest.mark.parametrize(
    ("name", "kind"),
    [
        ("connect_packet_v3.bin", ConnectRequest),
        ("discovery_packet_v3.bin", DiscoveryRequest),
        ("echorequest_packet_v3.bin", EchoRequest),
        ("echoresponse_packet_v3.bin", EchoResponse),
        ("mocapframe_packet_occluded_v3.bin", FrameOfData),
        ("mocapframe_packet_v3.bin", FrameOfData),
        ("modeldef_packet_v3.bin", ModelDefinitions),
        ("requestmodeldef_packet_v3.bin", RequestModelDefinitions),
        ("serverinfo_packet_v3.bin", ServerInfo),
    ],
)
def test_real_packets_decode_to_their_type(name: str, kind: type) -> None:
    assert isinstance(decode_packet(payload(name), V30), kind)


def test_server_info_gives_the_version_and_the_app() -> None:
    info = decode_packet(payload("serverinfo_packet_v3.bin"), V30)
    assert info == ServerInfo(
        "Motive",
        Version(2, 1, 0, 0),
        Version(3, 0, 0, 0),
        ConnectionInfo(3312787, 1511, True, "239.255.42.99"),
    )


def test_connect_and_discovery_carry_natnetlib_3() -> None:
    for name in ("connect_packet_v3.bin", "discovery_packet_v3.bin"):
        message = decode_packet(payload(name), V30)
        assert isinstance(message, (ConnectRequest, DiscoveryRequest))
        assert (message.app_name, message.natnet_version) == ("NatNetLib", Version(3, 0))


def test_echo_packets() -> None:
    request = decode_packet(payload("echorequest_packet_v3.bin"), V30)
    response = decode_packet(payload("echoresponse_packet_v3.bin"), V30)
    assert request == EchoRequest(278554190)
    assert response == EchoResponse(278554190, 1416498545924)


def test_model_definitions_name_the_rigid_body() -> None:
    defs = decode_packet(payload("modeldef_packet_v3.bin"), V30)
    assert isinstance(defs, ModelDefinitions)
    (body,) = defs.rigid_bodies
    assert (body.name, body.id, body.parent_id, body.offset) == ("RaceQuad", 2, -1, (0, 0, 0))
    assert len(body.markers) == 5
    assert body.markers[0].offset == pytest.approx((0.16116, 0.03505, -0.03218), abs=1e-5)
    assert defs.rigid_body_names() == {2: "RaceQuad"}
    assert [(s.name, s.marker_names) for s in defs.marker_sets] == [
        ("RaceQuad", tuple(f"Marker{i}" for i in range(1, 6))),
        ("all", tuple(f"RaceQuad_{i}" for i in range(1, 6))),
    ]


def test_the_occluded_frame_has_marker_sets_and_an_occluded_marker() -> None:
    frame = decode_packet(payload("mocapframe_packet_occluded_v3.bin"), V30)
    assert isinstance(frame, FrameOfData)
    assert frame.frame_number == 269007
    assert [s.name for s in frame.marker_sets] == ["FakeTree", "all"]
    assert [len(s.positions) for s in frame.marker_sets] == [5, 5]
    assert [b.id for b in frame.rigid_bodies] == [7]
    assert any(m.occluded for m in frame.labeled_markers)


def test_every_frame_in_the_capture_decodes(frames: dict[int, FrameOfData]) -> None:
    assert len(frames) == 518
    assert sorted(frames) == list(range(162734, 163252))
    for frame in frames.values():
        body = frame.rigid_body(2)
        assert body is not None and body.valid
        assert frame.camera_mid_exposure_ticks < frame.camera_data_received_ticks
        assert frame.camera_data_received_ticks <= frame.transmit_ticks
        assert frame.end_tag == 0
    stamps = [frames[n].timestamp_s for n in sorted(frames)]
    steps = [b - a for a, b in itertools.pairwise(stamps)]
    assert steps == pytest.approx([1 / 120] * len(steps), abs=1e-6)


def test_every_message_in_the_capture_decodes(capture: list[bytes]) -> None:
    kinds = {type(decode_packet(packet, V30)).__name__ for packet in capture}
    assert kinds == {
        "FrameOfData",
        "EchoRequest",
        "EchoResponse",
        "Request",
        "Response",
        "DiscoveryRequest",
        "ConnectRequest",
        "ServerInfo",
        "UnrecognizedRequest",
        "RequestModelDefinitions",
        "ModelDefinitions",
    }
    responses = [decode_packet(p, V30) for p in capture if p[0] == MessageId.RESPONSE]
    frame_rate = [r for r in responses if isinstance(r, Response) and r.code is not None]
    assert frame_rate[0].code_as_float == 120.0  # the answer to "FrameRate"


# ---------------------------------------------------------------- against SampleClient
def _sample_client_frames() -> dict[int, dict[str, object]]:
    """What OptiTrack's SampleClient printed, per FrameID."""
    text = (DATA / "SampleClient_output.txt").read_text()
    out: dict[int, dict[str, object]] = {}
    for block in text.split("FrameID : ")[1:]:
        frame_id = int(block.split("\n", 1)[0])
        entry: dict[str, object] = {
            "timestamp": re.search(r"Timestamp : (\S+)", block).group(1),  # type: ignore[union-attr]
            "other": int(re.search(r"Other Markers \[Count=(\d+)\]", block).group(1)),  # type: ignore[union-attr]
            "labeled": re.findall(
                r"Labeled Marker \[ModelID=(\d+), MarkerID=(\d+), Occluded=(\d)", block
            ),
        }
        bodies = re.findall(
            r"Rigid Body \[ID=(\d+)\s+Error=(\S+)\s+Valid=(\d)\]\n"
            r"\tx\ty\tz\tqx\tqy\tqz\tqw\n\t(.*)",
            block,
        )
        entry["bodies"] = {
            int(i): (err, valid == "1", values.split("\t")) for i, err, valid, values in bodies
        }
        out[frame_id] = entry
    return out


def _as_printed(value: float, text: str) -> bool:
    """``value`` printed with two decimals gives ``text`` (either rounding of a tie).

    SampleClient ran on Windows, whose printf rounds exact binary ties (1356.125) away from
    zero where Python rounds them to even, so the test allows both.
    """
    return abs(value - float(text)) <= 0.005 + 1e-9 and len(text.split(".")[-1]) == 2


def test_rigid_body_2_matches_what_sample_client_printed(frames: dict[int, FrameOfData]) -> None:
    printed = _sample_client_frames()
    assert len(printed) == 251
    assert min(printed) == 162734 and max(printed) == 162984
    exact = 0
    for frame_id, entry in printed.items():
        frame = frames[frame_id]  # every frame SampleClient printed is in the capture
        error, valid, values = entry["bodies"][2]  # type: ignore[index]
        body = frame.rigid_body(2)
        assert body is not None
        ours = (*body.position, *body.quaternion_xyzw)
        assert len(values) == 7
        assert all(_as_printed(v, t) for v, t in zip(ours, values, strict=True)), frame_id
        exact += [f"{v:.2f}" for v in ours] == values
        assert _as_printed(body.mean_error, error)
        assert body.valid == valid
        assert _as_printed(frame.timestamp_s, entry["timestamp"])  # type: ignore[arg-type]
        assert len(frame.unlabeled_markers) == entry["other"]
        labeled = [
            (str(m.model_id), str(m.marker_id), str(int(m.occluded))) for m in frame.labeled_markers
        ]
        assert labeled == entry["labeled"]
    assert exact == len(printed)  # the pose values have no ties: the strings match exactly


# ---------------------------------------------------------------- exact re-encoding
def test_real_packets_re_encode_to_the_same_bytes(capture: list[bytes]) -> None:
    exact = 0
    for packet in capture:
        message = decode_packet(packet, V30)
        again = encode_packet(message, V30)
        if isinstance(message, (ServerInfo, Response, UnrecognizedRequest, Request)):
            # Motive leaves junk after the strings; the decoded message is what matters.
            assert decode_packet(again, V30) == message
        else:
            assert again == packet, type(message).__name__
            exact += 1
    assert exact >= 518 + 9 + 9 + 1 + 1 + 1 + 1
    for name in ("modeldef_packet_v3.bin", "mocapframe_packet_occluded_v3.bin"):
        assert encode_packet(decode_packet(payload(name), V30), V30) == payload(name)


# ---------------------------------------------------------------- round trips 3.x / 4.x
def _rich_frame(v: Version) -> FrameOfData:
    """A frame using every block the version has, with float32-representable values."""
    if v.major >= 3:
        pose = RigidBodyPose(7, (0.5, 1.25, -2.0), (0.0, 0.5, 0.0, -0.75), True, 0.25, 0x0004)
    else:  # markers travel inside the rigid body; params (and so extra bits) from 2.6
        inner = (RigidBodyMarker((1.0, 2.0, 3.0), 11, 0.015625), RigidBodyMarker((0.5,) * 3, 12))
        pose = RigidBodyPose(7, (0.5, 1.25, -2.0), (0.0, 0.5, 0.0, -0.75), True, 0.25, 0, inner)
    lost = RigidBodyPose(8, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0), valid=v < (2, 6))
    labeled = LabeledMarker((2 << 16) | 3, (0.125, 0.25, 0.375), 0.015625)
    if v >= (2, 6):
        labeled = LabeledMarker(labeled.id, labeled.position, labeled.size, 0x0A)
    if v.major >= 3:
        labeled = LabeledMarker(labeled.id, labeled.position, labeled.size, 0x0A, 0.0009765625)
    return FrameOfData(
        frame_number=123456,
        timestamp_s=1356.1166666666666 if v >= (2, 7) else 1356.125,
        rigid_bodies=(pose, lost),
        marker_sets=(MarkerSet("RaceQuad", ((1.0, 2.0, 3.0), (-1.5, 0.0, 2.25))), MarkerSet("all")),
        unlabeled_markers=((0.5, 0.25, 0.125),),
        skeletons=(Skeleton(3, (pose,)),) if v >= (2, 1) else (),
        assets=(
            (
                Asset(
                    40,
                    (AssetRigidBody(41, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 0.5, 1),),
                    (AssetMarker(42, (0.0, 1.0, 0.0), 0.25, 2, 0.125),),
                ),
            )
            if v >= (4, 1)
            else ()
        ),
        labeled_markers=(labeled,) if v >= (2, 3) else (),
        force_plates=(AnalogData(1, ((1.0, 2.0), (3.0,), ())),) if v >= (2, 9) else (),
        devices=(AnalogData(2, ((0.5,),)),) if v >= (2, 11) else (),
        software_latency_s=0.0078125 if v.major < 3 else 0.0,
        timecode=0x01020304,
        timecode_subframe=5,
        camera_mid_exposure_ticks=1416497730518 if v.major >= 3 else 0,
        camera_data_received_ticks=1416497745808 if v.major >= 3 else 0,
        transmit_ticks=1416497748722 if v.major >= 3 else 0,
        precision_timestamp_s=1700000000 if v >= (4, 1) else 0,
        precision_timestamp_frac=12345 if v >= (4, 1) else 0,
        params=0x03,
    )


def _rich_model_definitions(v: Version) -> ModelDefinitions:
    markers: tuple[RigidBodyMarkerDescription, ...] = ()
    if v.major >= 3:
        names = ("m1", "m2") if v.major >= 4 else ("", "")
        markers = tuple(
            RigidBodyMarkerDescription(o, label, n)
            for o, label, n in zip(
                ((0.25, 0.0, 0.5), (-0.25, 0.125, 0.0)), (0, 7), names, strict=True
            )
        )
    orientation = (0.0, 0.0, 0.5, 0.75) if v >= (4, 2) else (0.0, 0.0, 0.0, 1.0)
    body = RigidBodyDescription("RaceQuad", 2, -1, (0.0, 0.5, 0.0), markers, orientation)
    bone = RigidBodyDescription("bone", 6, 2, (1.0, 0.0, 0.0), markers, orientation)
    asset_marker = MarkerDescription("a", 1, (0.5, 0.5, 0.5), 0.25, 3)
    datasets: list[object] = [
        MarkerSetDescription("RaceQuad", ("Marker1", "Marker2")),
        body,
        SkeletonDescription("Skel", 5, (body, bone)),
        CameraDescription("cam1", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0)),
        AssetDescription("trolley", 1, 9, (body,), (asset_marker,)),
    ]
    if v.major >= 3:
        datasets += [
            ForcePlateDescription(
                1, "FP-01", 0.5, 0.75, (0.0, 0.0, 0.0),
                tuple(tuple(float(r * 12 + c) for c in range(12)) for r in range(12)),
                ((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (0.5, 0.0, 0.75), (0.0, 0.0, 0.75)),
                2, 1, ("Fx", "Fy", "Fz"),
            ),
            DeviceDescription(3, "NI-DAQ", "SN1", 0, 1, ("ai0", "ai1")),
        ]  # fmt: skip
    if v >= (4, 1):
        datasets.append(UnknownDescription(77, b"\x01\x02\x03"))
    return ModelDefinitions(tuple(datasets))  # type: ignore[arg-type]


def _every_message(v: Version) -> list[Message]:
    return [
        ConnectRequest("mantagrid", Version(0, 1), Version(4, 1)),
        DiscoveryRequest("NatNetLib", Version(3, 0), Version(3, 0)),
        ServerInfo("Motive", Version(3, 1), v, ConnectionInfo(10**9, 1511, True, "239.255.42.99")),
        ServerInfo("Motive", Version(1, 10), v),
        Request("FrameRate"),
        Response(code=-1),
        Response(text="Bitstream,4.1"),
        RequestModelDefinitions(),
        _rich_model_definitions(v),
        RequestFrameOfData(),
        _rich_frame(v),
        MessageString("hello"),
        Disconnect(),
        KeepAlive(),
        DisconnectByTimeout(),
        EchoRequest(2**64 - 1),
        EchoResponse(5, 6),
        UnrecognizedRequest(),
    ]


ROUND_TRIP_VERSIONS = [Version(3, 0), Version(3, 1), Version(4, 0), Version(4, 1)]
OTHER_VERSIONS = [Version(2, 0), Version(2, 5), Version(2, 7), Version(2, 11), Version(4, 2)]


@pytest.mark.parametrize("v", ROUND_TRIP_VERSIONS + OTHER_VERSIONS, ids=str)
def test_every_message_round_trips_exactly(v: Version) -> None:
    for message in _every_message(v):
        packet = encode_packet(message, v)
        assert decode_packet(packet, v) == message, type(message).__name__
        assert encode_packet(decode_packet(packet, v), v) == packet
        assert ENCODERS[type(message)](message, v) == packet


def test_every_message_type_has_an_encoder() -> None:
    assert {type(m) for m in _every_message(Version(4, 1))} == set(ENCODERS)


def test_4_1_frames_carry_block_sizes_and_4_0_frames_do_not() -> None:
    frame = _rich_frame(Version(4, 1))
    frame_40 = _rich_frame(Version(4, 0))
    size_41 = len(encode_packet(frame, "4.1"))
    size_40 = len(encode_packet(frame_40, "4.0"))
    # 4.1 adds 8 byte counts, an asset block and the precision timestamp.
    assert size_41 > size_40
    with pytest.raises(NatNetDecodeError):
        decode_packet(encode_packet(frame, "4.1"), "4.0")


def test_a_wrong_4_1_byte_count_is_an_error() -> None:
    packet = bytearray(
        encode_packet(FrameOfData(1, rigid_bodies=(_rich_frame(V30).rigid_bodies)), "4.1")
    )
    # frame number (4), marker set count (4), its byte count (4): then the unlabeled count.
    struct.pack_into("<i", packet, 4 + 4 + 4, 1)  # the marker-set block claims 1 byte
    with pytest.raises(NatNetDecodeError, match=r"byte count|declares"):
        decode_packet(bytes(packet), "4.1")


def test_a_hand_built_4_1_frame_decodes() -> None:
    """Independent of our encoder: built field by field from OptiTrack's layout."""
    body = struct.pack("<i", 42)  # frame number
    body += struct.pack("<ii", 0, 0)  # marker sets: count, bytes
    body += struct.pack("<ii", 0, 0)  # unlabeled markers
    rb = struct.pack("<i3f4ffh", 5, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0, 0.001, 1)
    body += struct.pack("<ii", 1, len(rb)) + rb  # rigid bodies
    body += struct.pack("<ii", 0, 0)  # skeletons
    body += struct.pack("<ii", 0, 0)  # assets (4.1+)
    body += struct.pack("<ii", 0, 0)  # labeled markers
    body += struct.pack("<ii", 0, 0)  # force plates
    body += struct.pack("<ii", 0, 0)  # devices
    body += struct.pack("<IId", 0, 0, 12.5)  # timecode, subframe, timestamp
    body += struct.pack("<QQQ", 100, 200, 300)  # mid-exposure, received, transmit
    body += struct.pack("<II", 7, 8)  # precision timestamp (4.1+)
    body += struct.pack("<hi", 0, 0)  # params, end of data
    frame = decode_packet(struct.pack("<HH", 7, len(body)) + body, "4.1")
    assert isinstance(frame, FrameOfData)
    assert frame.frame_number == 42 and frame.timestamp_s == 12.5
    (rigid,) = frame.rigid_bodies
    assert (rigid.id, rigid.position, rigid.quaternion_xyzw, rigid.valid) == (
        5, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0), True
    )  # fmt: skip
    assert rigid.mean_error == pytest.approx(0.001)
    assert (frame.precision_timestamp_s, frame.precision_timestamp_frac) == (7, 8)
    assert frame.transmit_ticks == 300


def test_a_hand_built_2_5_frame_decodes() -> None:
    """NatNet 2.5: markers inside rigid bodies, no params, latency, float timestamp."""
    body = (
        struct.pack("<i", 9)
        + struct.pack("<i", 0)
        + struct.pack("<i", 1)
        + struct.pack("<3f", 1, 2, 3)
    )
    body += struct.pack("<i", 1) + struct.pack("<i3f4f", 4, 0.5, 0.5, 0.5, 0, 0, 0, 1)
    body += (
        struct.pack("<i3f3f", 2, 1, 1, 1, 2, 2, 2)
        + struct.pack("<ii", 10, 11)
        + struct.pack("<ff", 0.25, 0.5)
    )
    body += struct.pack("<f", 0.125)  # mean error
    body += struct.pack("<i", 0)  # skeletons (2.1+)
    body += struct.pack("<i", 1) + struct.pack("<i3ff", 65537, 1, 2, 3, 0.5)  # labeled (2.3+)
    body += struct.pack("<f", 0.004)  # software latency (< 3.0)
    body += struct.pack("<II", 0, 0) + struct.pack("<f", 2.5)  # timecode, float timestamp
    body += struct.pack("<hi", 0, 0)
    frame = decode_packet(struct.pack("<HH", 7, len(body)) + body, "2.5")
    assert isinstance(frame, FrameOfData)
    (rb,) = frame.rigid_bodies
    assert (rb.id, rb.valid, rb.mean_error) == (4, True, 0.125)
    assert [m.id for m in rb.markers] == [10, 11]
    assert rb.markers[1].position == (2.0, 2.0, 2.0)
    assert frame.unlabeled_markers == ((1.0, 2.0, 3.0),)
    assert frame.labeled_markers[0].model_id == 1 and frame.labeled_markers[0].marker_id == 1
    assert frame.timestamp_s == 2.5
    assert frame.software_latency_s == pytest.approx(0.004)


# ---------------------------------------------------------------- malformed input
REAL = [
    "mocapframe_packet_v3.bin",
    "mocapframe_packet_occluded_v3.bin",
    "modeldef_packet_v3.bin",
    "serverinfo_packet_v3.bin",
    "echorequest_packet_v3.bin",
    "echoresponse_packet_v3.bin",
    "connect_packet_v3.bin",
    "discovery_packet_v3.bin",
]


@pytest.mark.parametrize("name", REAL)
def test_truncated_real_packets_raise_at_every_cut(name: str) -> None:
    packet = payload(name)
    for cut in range(len(packet)):
        with pytest.raises(NatNetDecodeError):
            decode_packet(packet[:cut], V30)


@pytest.mark.parametrize(
    "name",
    ["mocapframe_packet_v3.bin", "mocapframe_packet_occluded_v3.bin", "modeldef_packet_v3.bin"],
)
def test_bodies_cut_short_raise_even_with_a_matching_header(name: str) -> None:
    packet = payload(name)
    for cut in range(len(packet) - 4):
        short = struct.pack("<HH", packet[0], cut) + packet[4 : 4 + cut]
        with pytest.raises(NatNetDecodeError):
            decode_packet(short, V30)


def test_server_info_cut_short_raises_except_at_the_2x_length() -> None:
    packet = payload("serverinfo_packet_v3.bin")
    for cut in range(len(packet) - 4):
        short = struct.pack("<HH", 1, cut) + packet[4 : 4 + cut]
        if cut == 264:  # a NatNet 2.x server info: no connection block
            assert decode_packet(short, V30).connection is None  # type: ignore[union-attr]
        else:
            with pytest.raises(NatNetDecodeError):
                decode_packet(short, V30)


@pytest.mark.parametrize("version", ["1.4", "5.0", "9", "x.y", (4, 300), ()])
def test_unsupported_versions_raise_decode_errors(version: object) -> None:
    with pytest.raises(NatNetDecodeError):
        decode_packet(payload("mocapframe_packet_v3.bin"), version)  # type: ignore[arg-type]


def test_unknown_message_ids_raise() -> None:
    with pytest.raises(NatNetDecodeError, match="unknown message id"):
        decode_packet(struct.pack("<HH", 55, 0), V30)


def test_bytes_after_the_declared_length_are_ignored() -> None:
    # The OptiTrack Python sample appends a NUL to NAT_REQUEST_MODELDEF.
    assert decode_packet(payload("requestmodeldef_packet_v3.bin") + b"\0", V30) == (
        RequestModelDefinitions()
    )


def test_encoding_out_of_range_values_raises() -> None:
    with pytest.raises(NatNetEncodeError):
        encode_packet(FrameOfData(2**40), V30)
    with pytest.raises(NatNetEncodeError):
        encode_packet(MarkerSet("x"), V30)  # type: ignore[arg-type]
    with pytest.raises(NatNetEncodeError):
        encode_packet(Request("a\0b"), V30)
    too_many = tuple(RigidBodyPose(i, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)) for i in range(2000))
    with pytest.raises(NatNetEncodeError, match="exceeds"):
        encode_packet(FrameOfData(1, rigid_bodies=too_many), V30)
    with pytest.raises(NatNetEncodeError):
        encode_packet(FrameOfData(1, assets=(Asset(1),)), "4.0")


# ---------------------------------------------------------------- capture files
def test_the_pcapng_capture_yields_every_udp_datagram() -> None:
    datagrams = read_udp(DATA / "traffic.pcapng")
    assert len(datagrams) == 550
    assert is_capture_file(DATA / "traffic.pcapng")
    assert not is_capture_file(DATA / "mocapframe_packet_v3.bin")
    first = datagrams[0]
    assert (first.src, first.dst_port) == ("192.168.0.100", 1510)
    assert first.timestamp_s > 1.4e9  # seconds since the epoch (2017)
    frames = [d for d in datagrams if d.payload[0] == MessageId.FRAMEOFDATA]
    assert len(frames) == 518
    assert {(d.src_port, d.dst, d.dst_port) for d in frames} == {(1511, "239.255.42.99", 1511)}


def _classic_pcap(records: list[tuple[float, bytes]], nanoseconds: bool = False) -> bytes:
    magic = 0xA1B23C4D if nanoseconds else 0xA1B2C3D4
    out = struct.pack("<IHHiIII", magic, 2, 4, 0, 0, 65535, 1)
    for stamp, frame in records:
        fraction = round((stamp % 1) * (1e9 if nanoseconds else 1e6))
        out += struct.pack("<IIII", int(stamp), fraction, len(frame), len(frame)) + frame
    return out


def _ipv4(src: str, dst: str, ident: int, offset: int, more: bool, data: bytes) -> bytes:
    import socket

    flags = (0x2000 if more else 0) | (offset // 8)
    header = struct.pack(
        ">BBHHHBBH4s4s", 0x45, 0, 20 + len(data), ident, flags, 64, 17, 0,
        socket.inet_aton(src), socket.inet_aton(dst),
    )  # fmt: skip
    return header + data


def test_a_classic_pcap_with_a_fragmented_frame_is_reassembled() -> None:
    big_frame = encode_packet(
        FrameOfData(
            5,
            rigid_bodies=tuple(
                RigidBodyPose(i, (float(i), 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)) for i in range(100)
            ),
        ),
        "4.1",
    )
    udp = struct.pack(">HHHH", 1511, 1511, 8 + len(big_frame), 0) + big_frame
    ethernet = b"\x01\x00\x5e\x7f\xff\x63" + b"\x02" * 6 + b"\x08\x00"
    records = []
    chunk = 1480
    for k, start in enumerate(range(0, len(udp), chunk)):
        more = start + chunk < len(udp)
        packet = _ipv4("10.0.0.2", "239.255.42.99", 77, start, more, udp[start : start + chunk])
        records.append((1000.0 + k * 1e-4, ethernet + packet))
    records.reverse()  # fragments may arrive out of order
    small = encode_packet(KeepAlive(), V30)
    small_udp = struct.pack(">HHHH", 50000, 1510, 8 + len(small), 0) + small
    records.append((1001.5, ethernet + _ipv4("10.0.0.3", "10.0.0.2", 78, 0, False, small_udp)))
    for nanoseconds in (False, True):
        datagrams = list(udp_datagrams(_classic_pcap(records, nanoseconds)))
        assert [d.payload for d in datagrams] == [big_frame, small]
        assert datagrams[1].timestamp_s == pytest.approx(1001.5)
        assert datagrams[1].src_port == 50000
    decoded = decode_packet(datagrams[0].payload, "4.1")
    assert isinstance(decoded, FrameOfData) and len(decoded.rigid_bodies) == 100


def test_bad_capture_files_raise(tmp_path: Path) -> None:
    with pytest.raises(CaptureFileError):
        list(udp_datagrams(b"not a capture at all"))
    pcapng = (DATA / "traffic.pcapng").read_bytes()
    with pytest.raises(CaptureFileError):
        list(udp_datagrams(pcapng[: len(pcapng) // 2 + 3]))
    with pytest.raises(CaptureFileError):
        read_udp(tmp_path / "missing.pcap")


@pytest.mark.parametrize("version", ["2.0", "2.6", "2.11", "4.1", "4.2"])
def test_real_3_0_frames_read_with_a_wrong_layout_are_refused(version: str) -> None:
    # 3.0, 3.1 and 4.0 share one frame layout; 2.x and 4.1+ do not.
    with pytest.raises(NatNetDecodeError):
        decode_packet(payload("mocapframe_packet_v3.bin"), version)
    for same in ("3.1", "4.0"):
        assert decode_packet(payload("mocapframe_packet_v3.bin"), same) == decode_packet(
            payload("mocapframe_packet_v3.bin"), V30
        )


def test_the_4x_sample_client_connect_packet_gives_its_requested_version() -> None:
    # OptiTrack's NatNetClient.py (SDK 4.x) sends "Ping", zeros, and the version at 265.
    body = bytearray(270)
    body[0:4] = b"Ping"
    body[265:269] = bytes([4, 1, 0, 0])
    packet = struct.pack("<HH", 0, len(body) + 1) + bytes(body) + b"\0"
    message = decode_packet(packet, V30)
    assert message == ConnectRequest("Ping", Version(0), Version(4, 1))

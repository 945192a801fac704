"""Fuzzing the NatNet decoder: garbage gives NatNetDecodeError or a valid message, nothing else."""

from __future__ import annotations

import struct
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mantagrid.errors import CaptureFileError, NatNetDecodeError
from mantagrid.mocap.natnet.pcap import UdpDatagram, parse_capture, udp_datagrams
from mantagrid.mocap.natnet.protocol import (
    AnalogData,
    FrameOfData,
    LabeledMarker,
    MarkerSet,
    Message,
    MessageId,
    RigidBodyPose,
    Skeleton,
    Version,
    decode_packet,
    encode_packet,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "natnet-motive-2.1"
REAL = [
    (DATA / name).read_bytes()
    for name in (
        "mocapframe_packet_v3.bin",
        "mocapframe_packet_occluded_v3.bin",
        "modeldef_packet_v3.bin",
        "serverinfo_packet_v3.bin",
        "echoresponse_packet_v3.bin",
        "connect_packet_v3.bin",
    )
]
VERSIONS = [Version(2, 0), Version(2, 6), Version(2, 11), Version(3, 0), Version(3, 1)]
VERSIONS += [Version(4, 0), Version(4, 1), Version(4, 2)]
FUZZ = settings(
    max_examples=400, deadline=1000, suppress_health_check=[HealthCheck.too_slow], database=None
)

versions = st.sampled_from(VERSIONS)


def decodes_or_raises(data: bytes, version: Version) -> Message | None:
    """The contract: a typed message, or NatNetDecodeError (any other exception fails)."""
    try:
        return decode_packet(data, version)
    except NatNetDecodeError:
        return None


@FUZZ
@given(data=st.binary(max_size=512), version=versions)
def test_random_bytes(data: bytes, version: Version) -> None:
    decodes_or_raises(data, version)


@FUZZ
@given(
    message_id=st.sampled_from([int(m) for m in MessageId] + [0x100, 15, 99, 65535]),
    body=st.binary(max_size=400),
    version=versions,
)
def test_random_bodies_behind_a_valid_header(
    message_id: int, body: bytes, version: Version
) -> None:
    decodes_or_raises(struct.pack("<HH", message_id, len(body)) + body, version)


@st.composite
def mutated_real_packets(draw: st.DrawFn) -> bytes:
    packet = bytearray(draw(st.sampled_from(REAL)))
    for _ in range(draw(st.integers(1, 8))):
        kind = draw(st.sampled_from(["flip", "set", "insert", "delete", "count"]))
        at = draw(st.integers(0, len(packet) - 1))
        if kind == "flip":
            packet[at] ^= 1 << draw(st.integers(0, 7))
        elif kind == "set":
            packet[at] = draw(st.integers(0, 255))
        elif kind == "insert":
            packet[at:at] = draw(st.binary(min_size=1, max_size=8))
        elif kind == "delete" and len(packet) > 5:
            del packet[at : at + draw(st.integers(1, 8))]
        elif kind == "count" and at + 4 <= len(packet):  # a huge or negative int32 somewhere
            value = draw(st.sampled_from([-1, -(2**31), 2**31 - 1, 10**6, 65535]))
            struct.pack_into("<i", packet, at, value)
    if draw(st.booleans()) and len(packet) >= 4:  # keep the header's length honest
        struct.pack_into("<H", packet, 2, min(len(packet) - 4, 0xFFFF))
    return bytes(packet)


@FUZZ
@given(packet=mutated_real_packets(), version=versions)
def test_mutated_real_packets(packet: bytes, version: Version) -> None:
    decodes_or_raises(packet, version)


# ---------------------------------------------------------------- round-trip property
f32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(f32, f32, f32)
quat = st.tuples(f32, f32, f32, f32)
int32 = st.integers(-(2**31), 2**31 - 1)
names = st.text(st.characters(codec="utf-8", exclude_characters="\0"), max_size=12)


def rigid_bodies(version: Version) -> st.SearchStrategy[RigidBodyPose]:
    return st.builds(
        RigidBodyPose,
        id=int32,
        position=vec3,
        quaternion_xyzw=quat,
        valid=st.booleans(),
        mean_error=f32,
        extra_params=st.integers(0, 0xFFFF).map(lambda p: p & 0xFFFE),
    )


@st.composite
def frames(draw: st.DrawFn, version: Version) -> FrameOfData:
    bodies = st.lists(rigid_bodies(version), max_size=4).map(tuple)
    return FrameOfData(
        frame_number=draw(int32),
        timestamp_s=draw(st.floats(allow_nan=False)),
        rigid_bodies=draw(bodies),
        marker_sets=tuple(
            draw(
                st.lists(
                    st.builds(MarkerSet, names, st.lists(vec3, max_size=3).map(tuple)), max_size=2
                )
            )
        ),
        unlabeled_markers=tuple(draw(st.lists(vec3, max_size=3))),
        skeletons=tuple(draw(st.lists(st.builds(Skeleton, int32, bodies), max_size=2))),
        labeled_markers=tuple(
            draw(
                st.lists(
                    st.builds(LabeledMarker, int32, vec3, f32, st.integers(0, 0xFFFF), f32),
                    max_size=3,
                )
            )
        ),
        force_plates=tuple(
            draw(
                st.lists(
                    st.builds(
                        AnalogData,
                        int32,
                        st.lists(st.lists(f32, max_size=3).map(tuple), max_size=2).map(tuple),
                    ),
                    max_size=2,
                )
            )
        ),
        timecode=draw(st.integers(0, 2**32 - 1)),
        timecode_subframe=draw(st.integers(0, 2**32 - 1)),
        camera_mid_exposure_ticks=draw(st.integers(0, 2**64 - 1)),
        camera_data_received_ticks=draw(st.integers(0, 2**64 - 1)),
        transmit_ticks=draw(st.integers(0, 2**64 - 1)),
        precision_timestamp_s=draw(st.integers(0, 2**32 - 1)) if version >= (4, 1) else 0,
        precision_timestamp_frac=draw(st.integers(0, 2**32 - 1)) if version >= (4, 1) else 0,
        params=draw(st.integers(0, 0xFFFF)),
        end_tag=draw(int32),
    )


ROUND_TRIP = [Version(3, 0), Version(3, 1), Version(4, 0), Version(4, 1)]


@settings(max_examples=150, deadline=1000, database=None)
@given(data=st.data(), version=st.sampled_from(ROUND_TRIP))
def test_random_frames_round_trip_exactly(data: st.DataObject, version: Version) -> None:
    frame = data.draw(frames(version))
    packet = encode_packet(frame, version)
    assert decode_packet(packet, version) == frame
    assert encode_packet(decode_packet(packet, version), version) == packet


# ---------------------------------------------------------------- capture files
CAPTURE = (DATA / "traffic.pcapng").read_bytes()


def _block_ends(data: bytes) -> list[int]:
    ends = []
    offset = 0
    while offset < len(data):
        offset += struct.unpack_from("<I", data, offset + 4)[0]
        ends.append(offset)
    return ends


SMALL_CAPTURE = CAPTURE[: _block_ends(CAPTURE)[40]]  # the headers and 39 packet blocks
SMALL_ENDS = _block_ends(SMALL_CAPTURE)
CAPTURE_FUZZ = settings(
    max_examples=150, deadline=2000, suppress_health_check=[HealthCheck.too_slow], database=None
)


def _whole_before(position: int) -> list[UdpDatagram]:
    boundary = max([0] + [end for end in SMALL_ENDS if end <= position])
    return list(udp_datagrams(SMALL_CAPTURE[:boundary])) if boundary else []


@CAPTURE_FUZZ
@given(data=st.binary(max_size=2048))
def test_random_bytes_are_no_capture_or_a_damaged_one(data: bytes) -> None:
    for head in (b"", b"\xd4\xc3\xb2\xa1", struct.pack("<I", 0x0A0D0D0A)):
        try:
            capture = parse_capture(head + data)
        except CaptureFileError:
            continue
        assert sum(d.length for d in capture.damage) <= capture.size


@CAPTURE_FUZZ
@given(
    position=st.integers(0, len(SMALL_CAPTURE) - 1),
    garbage=st.binary(min_size=1, max_size=96),
)
def test_damage_anywhere_keeps_every_datagram_before_it(position: int, garbage: bytes) -> None:
    data = bytearray(SMALL_CAPTURE)
    data[position : position + len(garbage)] = garbage
    try:
        capture = parse_capture(bytes(data))
    except CaptureFileError:
        assert position < SMALL_ENDS[0]  # only a damaged section header can refuse the file
        return
    before = _whole_before(position)
    assert list(capture.datagrams[: len(before)]) == before


@CAPTURE_FUZZ
@given(cut=st.integers(0, len(SMALL_CAPTURE)))
def test_a_cut_anywhere_keeps_every_whole_block(cut: int) -> None:
    try:
        capture = parse_capture(SMALL_CAPTURE[:cut])
    except CaptureFileError:
        assert cut < SMALL_ENDS[0]
        return
    before = _whole_before(cut)
    assert list(capture.datagrams) == before
    boundary = max([0] + [end for end in SMALL_ENDS if end <= cut])
    assert capture.truncated_bytes == cut - boundary
    assert not capture.damaged

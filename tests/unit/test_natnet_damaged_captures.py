"""Damaged captures lose nothing that is readable: cut short, or corrupted in the middle.

The real Motive capture (``traffic.pcapng``, and the same packets as a classic pcap) is cut
at several points and corrupted in the middle; every frame whose block (record) is whole
must still come out, in order, and the damage must be reported (``mantagrid mocap decode``:
a warning line on stderr). The expected frames are worked out here from the file's own
block boundaries, independently of the reader under test.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import NamedTuple

import pytest
from typer.testing import CliRunner

from mantagrid.cli import app
from mantagrid.errors import CaptureFileError, MantagridError
from mantagrid.mocap.natnet.pcap import parse_capture, read_capture, read_udp

DATA = Path(__file__).resolve().parents[1] / "data" / "natnet-motive-2.1"
PCAPNG = (DATA / "traffic.pcapng").read_bytes()
ALL_FRAMES = list(range(162734, 163252))
runner = CliRunner()


class Record(NamedTuple):
    """One packet of the capture: where its block (record) starts and ends, its bytes."""

    start: int
    end: int
    packet: bytes


def pcapng_blocks(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, block type, length) of every block of a well-formed little-endian pcapng."""
    blocks = []
    offset = 0
    while offset < len(data):
        block_type, length = struct.unpack_from("<II", data, offset)
        blocks.append((offset, block_type, length))
        offset += length
    return blocks


def pcapng_records(data: bytes) -> list[Record]:
    records = []
    for offset, block_type, length in pcapng_blocks(data):
        if block_type == 6:
            captured = struct.unpack_from("<I", data, offset + 20)[0]
            records.append(
                Record(offset, offset + length, data[offset + 28 : offset + 28 + captured])
            )
    return records


def to_classic_pcap(data: bytes) -> tuple[bytes, list[Record]]:
    """The capture's packets as a classic pcap (Ethernet, microseconds) and its records."""
    out = bytearray(struct.pack("<IHHiIII", 0xA1B2C3D4, 2, 4, 0, 0, 65535, 1))
    records = []
    for offset, block_type, _ in pcapng_blocks(data):
        if block_type != 6:
            continue
        high, low, captured, original = struct.unpack_from("<IIII", data, offset + 12)
        ticks = (high << 32) | low  # the interface says if_tsresol 6: microseconds
        packet = data[offset + 28 : offset + 28 + captured]
        start = len(out)
        out += struct.pack("<IIII", ticks // 1_000_000, ticks % 1_000_000, captured, original)
        out += packet
        records.append(Record(start, len(out), packet))
    return bytes(out), records


PCAP, PCAP_RECORDS = to_classic_pcap(PCAPNG)
PCAPNG_RECORDS = pcapng_records(PCAPNG)


def frame_number(packet: bytes) -> int | None:
    """The NatNet frame number in an Ethernet/IPv4/UDP packet (None: not a frame of data)."""
    assert packet[12:14] == b"\x08\x00" and packet[14] == 0x45  # IPv4, 20-byte header
    payload = packet[42:]
    if struct.unpack_from("<H", payload)[0] != 7:
        return None
    number: int = struct.unpack_from("<i", payload, 4)[0]
    return number


def frames_of(records: list[Record]) -> list[int]:
    return [n for n in (frame_number(r.packet) for r in records) if n is not None]


def decode(path: Path) -> tuple[int, list[int], str]:
    result = runner.invoke(app, ["mocap", "decode", str(path)])
    lines = [json.loads(line) for line in result.stdout.splitlines() if line.strip()]
    return result.exit_code, [line["frame"] for line in lines], result.stderr


def test_the_helpers_see_every_frame_of_the_capture() -> None:
    assert frames_of(PCAPNG_RECORDS) == ALL_FRAMES
    assert frames_of(PCAP_RECORDS) == ALL_FRAMES
    assert len(PCAP_RECORDS) == 550


def _pcapng_cuts() -> list[int]:
    size = len(PCAPNG)
    records = PCAPNG_RECORDS
    return [
        size - 7,  # inside the closing interface statistics block: all 518 frames are whole
        records[100].end + 5,  # five bytes into a block header
        records[300].start + 40,  # in the middle of a packet
        size // 2,
        records[0].start + 1,  # one byte of the first packet block: no frame at all
    ]


def _pcap_cuts() -> list[int]:
    records = PCAP_RECORDS
    return [
        len(PCAP) - 7,  # the last frame loses its last bytes
        records[100].end + 5,  # five bytes into a record header
        records[300].start + 40,
        len(PCAP) // 2,
        24 + 3,  # three bytes of the first record header
    ]


@pytest.mark.parametrize("cut", _pcapng_cuts())
def test_a_pcapng_cut_short_prints_every_whole_frame_then_warns(tmp_path: Path, cut: int) -> None:
    path = tmp_path / "cut.pcapng"
    path.write_bytes(PCAPNG[:cut])
    last_whole = max(
        offset + length for offset, _, length in pcapng_blocks(PCAPNG) if offset + length <= cut
    )
    status, frames, stderr = decode(path)
    assert frames == frames_of([r for r in PCAPNG_RECORDS if r.end <= cut])
    assert status == 0, stderr
    (warning,) = [line for line in stderr.splitlines() if line.startswith("warning:")]
    assert warning == (
        f"warning: {path}: cut short: its last {cut - last_whole} byte(s), from byte "
        f"{last_whole}, are an incomplete pcapng block (not read)"
    )


@pytest.mark.parametrize("cut", _pcap_cuts())
def test_a_pcap_cut_short_prints_every_whole_frame_then_warns(tmp_path: Path, cut: int) -> None:
    path = tmp_path / "cut.pcap"
    path.write_bytes(PCAP[:cut])
    last_whole = max([24] + [r.end for r in PCAP_RECORDS if r.end <= cut])
    status, frames, stderr = decode(path)
    assert frames == frames_of([r for r in PCAP_RECORDS if r.end <= cut])
    assert status == 0, stderr
    (warning,) = [line for line in stderr.splitlines() if line.startswith("warning:")]
    assert warning == (
        f"warning: {path}: cut short: its last {cut - last_whole} byte(s), from byte "
        f"{last_whole}, are an incomplete pcap record (not read)"
    )


def test_a_capture_that_ends_on_a_block_boundary_is_not_damaged(tmp_path: Path) -> None:
    path = tmp_path / "no-statistics.pcapng"
    path.write_bytes(PCAPNG[: PCAPNG_RECORDS[-1].end])  # without the closing statistics block
    status, frames, stderr = decode(path)
    assert (status, frames) == (0, ALL_FRAMES)
    assert "warning" not in stderr


def test_the_library_keeps_what_a_cut_capture_holds() -> None:
    cut = PCAPNG_RECORDS[200].start + 17
    capture = parse_capture(PCAPNG[:cut], "cut.pcapng")
    assert len(capture.datagrams) == 200
    assert capture.truncated_bytes == 17
    assert not capture.damaged
    (damage,) = capture.damage
    assert (damage.offset, damage.length, damage.truncated, damage.resumed_at) == (
        PCAPNG_RECORDS[200].start,
        17,
        True,
        None,
    )
    whole = parse_capture(PCAPNG, "traffic.pcapng")
    assert (len(whole.datagrams), whole.damage, whole.truncated_bytes) == (550, (), 0)


def test_the_strict_reader_still_refuses_a_cut_capture(tmp_path: Path) -> None:
    path = tmp_path / "cut.pcapng"
    path.write_bytes(PCAPNG[:-7])
    with pytest.raises(CaptureFileError, match="cut short"):
        read_udp(path)
    assert len(read_capture(path).datagrams) == 550


def _expect_lost(records: list[Record], lost: set[int]) -> list[int]:
    return frames_of([r for k, r in enumerate(records) if k not in lost])


def test_a_pcapng_block_with_a_corrupted_length_is_skipped(tmp_path: Path) -> None:
    k = 200
    assert frame_number(PCAPNG_RECORDS[k].packet) is not None
    data = bytearray(PCAPNG)
    struct.pack_into("<I", data, PCAPNG_RECORDS[k].start + 4, 0xDEADBEEF)
    path = tmp_path / "bad-length.pcapng"
    path.write_bytes(data)
    status, frames, stderr = decode(path)
    assert frames == _expect_lost(PCAPNG_RECORDS, {k})
    assert len(frames) == 517
    assert status == 1
    start, end = PCAPNG_RECORDS[k].start, PCAPNG_RECORDS[k].end
    assert (
        f"warning: {path}: damaged at byte {start}: bad pcapng block length 3735928559; "
        f"skipped {end - start} byte(s), went on at byte {end}"
    ) in stderr.splitlines()


def test_a_zeroed_stretch_across_two_pcapng_blocks_loses_only_those(tmp_path: Path) -> None:
    k = 250
    zero_from = PCAPNG_RECORDS[k].start + 4
    zero_to = PCAPNG_RECORDS[k + 1].start + 8
    data = bytearray(PCAPNG)
    data[zero_from:zero_to] = bytes(zero_to - zero_from)
    path = tmp_path / "zeroed.pcapng"
    path.write_bytes(data)
    status, frames, stderr = decode(path)
    assert frames == _expect_lost(PCAPNG_RECORDS, {k, k + 1})
    assert status == 1
    start, resume = PCAPNG_RECORDS[k].start, PCAPNG_RECORDS[k + 2].start
    assert f"warning: {path}: damaged at byte {start}: " in stderr
    assert f"skipped {resume - start} byte(s), went on at byte {resume}" in stderr


def test_a_pcap_record_with_a_corrupted_length_is_skipped(tmp_path: Path) -> None:
    k = 300
    data = bytearray(PCAP)
    struct.pack_into("<I", data, PCAP_RECORDS[k].start + 8, 0x7FFFFFF0)
    path = tmp_path / "bad-length.pcap"
    path.write_bytes(data)
    status, frames, stderr = decode(path)
    assert frames == _expect_lost(PCAP_RECORDS, {k})
    assert status == 1
    start, end = PCAP_RECORDS[k].start, PCAP_RECORDS[k].end
    assert f"warning: {path}: damaged at byte {start}: " in stderr
    assert f"skipped {end - start} byte(s), went on at byte {end}" in stderr


def test_a_zeroed_stretch_across_two_pcap_records_loses_only_those(tmp_path: Path) -> None:
    k = 400
    data = bytearray(PCAP)
    zero_from, zero_to = PCAP_RECORDS[k].start, PCAP_RECORDS[k + 1].start + 16
    data[zero_from:zero_to] = bytes(zero_to - zero_from)
    path = tmp_path / "zeroed.pcap"
    path.write_bytes(data)
    status, frames, stderr = decode(path)
    assert frames == _expect_lost(PCAP_RECORDS, {k, k + 1})
    assert status == 1
    resume = PCAP_RECORDS[k + 2].start
    assert f"went on at byte {resume}" in stderr


def test_garbage_to_the_end_keeps_everything_before_it(tmp_path: Path) -> None:
    k = 450
    start = PCAPNG_RECORDS[k].start
    data = PCAPNG[:start] + b"\xff" * (len(PCAPNG) - start)
    path = tmp_path / "garbage-tail.pcapng"
    path.write_bytes(data)
    status, frames, stderr = decode(path)
    assert frames == frames_of(PCAPNG_RECORDS[:k])
    assert status == 1
    assert (
        f"warning: {path}: damaged at byte {start}: bad pcapng block length 4294967295; "
        f"the {len(data) - start} byte(s) after it could not be read"
    ) in stderr.splitlines()


def test_several_files_are_each_decoded_and_bad_ones_reported(tmp_path: Path) -> None:
    cut = tmp_path / "cut.pcapng"
    cut.write_bytes(PCAPNG[: PCAPNG_RECORDS[100].start + 9])
    missing = tmp_path / "missing.pcapng"
    files = [cut, missing, tmp_path, DATA / "traffic.pcapng"]
    result = runner.invoke(app, ["mocap", "decode", *map(str, files)])
    frames = [json.loads(line)["frame"] for line in result.stdout.splitlines()]
    assert frames == frames_of(PCAPNG_RECORDS[:100]) + ALL_FRAMES
    assert f"error: {missing}: no such file" in result.stderr.splitlines()
    assert f"error: {tmp_path}: is a directory" in result.stderr.splitlines()
    assert f"warning: {cut}: cut short: its last 9 byte(s)" in result.stderr
    assert isinstance(result.exception, MantagridError)
    assert str(result.exception) == f"2 of 4 files could not be read: {missing}, {tmp_path}"


@pytest.mark.parametrize(
    ("name", "data", "message"),
    [
        (
            "c.pcapng",
            PCAPNG[:100],
            "pcapng section header unreadable (block of 188 bytes runs past the end of the "
            "file): nothing to read",
        ),
        (
            "c.pcapng",
            PCAPNG[:10],
            "pcapng section header unreadable (incomplete block header at the end of the "
            "file): nothing to read",
        ),
        ("c.pcap", PCAP[:18], "pcap header cut short (18 of 24 bytes): nothing to read"),
    ],
)
def test_a_capture_cut_inside_its_header_is_one_error(
    tmp_path: Path, name: str, data: bytes, message: str
) -> None:
    path = tmp_path / name
    path.write_bytes(data)
    result = runner.invoke(app, ["mocap", "decode", str(path)])
    assert result.stdout == ""
    assert isinstance(result.exception, CaptureFileError)
    assert str(result.exception) == f"{path}: {message}"

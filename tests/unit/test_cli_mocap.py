"""``mantagrid mocap decode`` and ``mantagrid mocap serve`` through the CLI app."""

from __future__ import annotations

import json
import random
import socket
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mantagrid.cli import app
from mantagrid.errors import CaptureFileError, ConfigError, MantagridError
from mantagrid.mocap.natnet.protocol import (
    FrameOfData,
    RigidBodyPose,
    encode_packet,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "natnet-motive-2.1"
runner = CliRunner()


def json_lines(text: str) -> list[dict[str, object]]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def check_shape(line: dict[str, object]) -> None:
    assert set(line) == {"frame", "timestamp", "rigid_bodies"}
    bodies = line["rigid_bodies"]
    assert isinstance(bodies, list)
    for body in bodies:
        assert set(body) == {"id", "pos", "quat", "valid"}
        assert len(body["pos"]) == 3 and len(body["quat"]) == 4
        assert isinstance(body["valid"], bool)


def test_decode_the_capture_prints_one_json_line_per_frame() -> None:
    result = runner.invoke(app, ["mocap", "decode", str(DATA / "traffic.pcapng")])
    assert result.exit_code == 0, result.output
    lines = json_lines(result.stdout)
    assert [line["frame"] for line in lines] == list(range(162734, 163252))
    for line in lines:
        check_shape(line)
    first = lines[0]["rigid_bodies"][0]  # type: ignore[index]
    assert first["id"] == 2 and first["valid"] is True
    assert [round(v, 2) for v in first["pos"]] == [0.17, 1.45, -0.73]
    assert [round(v, 2) for v in first["quat"]] == [-0.05, 0.51, 0.04, -0.86]
    assert lines[0]["timestamp"] == pytest.approx(1356.1167, abs=1e-4)
    assert "NatNet 3.0" in result.stderr  # learned from the capture's server info


def test_decode_bin_files() -> None:
    files = [DATA / "mocapframe_packet_v3.bin", DATA / "mocapframe_packet_occluded_v3.bin"]
    result = runner.invoke(app, ["mocap", "decode", *map(str, files)])
    assert result.exit_code == 0, result.output
    lines = json_lines(result.stdout)
    assert [line["frame"] for line in lines] == [162734, 269007]
    for line in lines:
        check_shape(line)


def test_decode_a_bin_that_is_not_a_frame_prints_nothing_on_stdout() -> None:
    result = runner.invoke(app, ["mocap", "decode", str(DATA / "serverinfo_packet_v3.bin")])
    assert result.exit_code == 0
    assert result.stdout == ""
    assert "NAT_SERVERINFO" in result.stderr


def test_decode_honours_the_version_option(tmp_path: Path) -> None:
    frame = FrameOfData(7, 1.5, (RigidBodyPose(3, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0)),))
    path = tmp_path / "frame41.bin"
    path.write_bytes(encode_packet(frame, "4.1"))
    result = runner.invoke(app, ["mocap", "decode", str(path), "--natnet-version", "4.1"])
    assert result.exit_code == 0, result.output
    (line,) = json_lines(result.stdout)
    assert line == {
        "frame": 7,
        "timestamp": 1.5,
        "rigid_bodies": [{"id": 3, "pos": [1.0, 2.0, 3.0], "quat": [0, 0, 0, 1], "valid": True}],
    }
    wrong = runner.invoke(app, ["mocap", "decode", str(path)])  # read as 3.0: fails
    assert wrong.exit_code == 1
    assert "could not be decoded" in wrong.stderr


def test_decode_errors_are_mantagrid_errors(tmp_path: Path) -> None:
    result = runner.invoke(app, ["mocap", "decode", str(tmp_path / "missing.bin")])
    assert isinstance(result.exception, ConfigError)
    assert str(result.exception) == f"{tmp_path / 'missing.bin'}: no such file"
    result = runner.invoke(
        app, ["mocap", "decode", str(DATA / "mocapframe_packet_v3.bin"), "--natnet-version", "9.0"]
    )
    assert isinstance(result.exception, ConfigError)


def decode_error(*args: str) -> MantagridError:
    result = runner.invoke(app, ["mocap", "decode", *args])
    assert result.stdout == ""
    assert isinstance(result.exception, MantagridError), result.output
    return result.exception


def test_decode_a_directory_says_so(tmp_path: Path) -> None:
    error = decode_error(str(tmp_path))
    assert isinstance(error, ConfigError)
    assert str(error) == f"{tmp_path}: is a directory"


@pytest.mark.skipif(not Path("/dev/null").exists(), reason="no /dev/null on this OS")
def test_decode_dev_null_and_an_empty_file_are_empty(tmp_path: Path) -> None:
    empty = tmp_path / "empty.pcapng"
    empty.touch()
    for path in (Path("/dev/null"), empty):
        error = decode_error(str(path))
        assert isinstance(error, CaptureFileError)
        assert str(error) == f"{path}: not a capture file: empty"


def test_decode_random_bytes_says_it_is_no_capture(tmp_path: Path) -> None:
    path = tmp_path / "random.bin"
    path.write_bytes(b"\x8e\x88" + random.Random(7).randbytes(998))  # id 34958: no NatNet id
    error = decode_error(str(path))
    assert isinstance(error, CaptureFileError)
    assert str(error) == (
        f"{path}: not a capture file: neither pcap nor pcapng (it starts with "
        f"{path.read_bytes()[:4].hex()}), nor a NatNet packet"
    )


def test_decode_a_wrong_port_base_names_the_ports_the_capture_holds() -> None:
    capture = DATA / "traffic.pcapng"
    error = decode_error(str(capture), "--port-base", "2000")
    assert isinstance(error, ConfigError)
    assert str(error) == (
        f"{capture}: no UDP traffic on ports 2000 and 2001 (--port-base 2000); the capture "
        "holds UDP ports 1511 (518 datagram(s)), 1510 (32 datagram(s)), 49467 (30 datagram(s)), "
        "49465 (2 datagram(s)); try --port-base 1510"
    )


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mantagrid.cli", *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


def test_decode_bad_input_is_one_error_line_and_exit_2(tmp_path: Path) -> None:
    result = run_cli("mocap", "decode", str(tmp_path))
    assert (result.returncode, result.stdout) == (2, "")
    assert result.stderr == f"error: {tmp_path}: is a directory\n"
    cut = tmp_path / "cut.pcapng"
    cut.write_bytes((DATA / "traffic.pcapng").read_bytes()[:-7])
    result = run_cli("mocap", "decode", str(cut), str(tmp_path / "nope.pcap"))
    assert result.returncode == 2
    assert len(result.stdout.splitlines()) == 518
    assert result.stderr.splitlines() == [
        f"warning: {cut}: cut short: its last 101 byte(s), from byte 218236, are an "
        "incomplete pcapng block (not read)",
        f"{cut}: 518 frame(s), NatNet 3.0",
        f"error: {tmp_path / 'nope.pcap'}: no such file",
        f"error: 1 of 2 files could not be read: {tmp_path / 'nope.pcap'}",
    ]
    result = run_cli("mocap", "decode", str(cut))
    assert (result.returncode, len(result.stdout.splitlines())) == (0, 518)


def free_port_pair() -> int:
    """A base port such that base and base + 1 are both free UDP ports."""
    for _ in range(50):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as a:
            a.bind(("127.0.0.1", 0))
            base = a.getsockname()[1]
            if base >= 65535:
                continue
            try:
                with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as b:
                    b.bind(("127.0.0.1", base + 1))
            except OSError:
                continue
            return int(base)
    raise RuntimeError("no free pair of UDP ports")


@pytest.mark.timeout(30)
def test_serve_runs_for_its_duration_and_answers() -> None:
    base = free_port_pair()
    args = ["mocap", "serve", "--port-base", str(base), "--scripted", "--bodies", "2"]
    result = runner.invoke(app, [*args, "--duration-s", "0.3", "--natnet-version", "3.1"])
    assert result.exit_code == 0, result.output
    assert "NatNet 3.1 server emulator" in result.stdout
    assert f"127.0.0.1:{base}" in result.stdout
    assert "body1 (id 1), body2 (id 2)" in result.stdout
    assert "stopped:" in result.stdout


def test_serve_refuses_versions_it_does_not_emulate() -> None:
    result = runner.invoke(app, ["mocap", "serve", "--natnet-version", "2.5", "--duration-s", "1"])
    assert isinstance(result.exception, ConfigError)


def test_the_packet_header_is_what_the_decoder_reads() -> None:
    # guard against the .bin test data being replaced by something else
    header = (DATA / "mocapframe_packet_v3.bin").read_bytes()[:4]
    assert struct.unpack("<HH", header) == (7, 332)


@pytest.mark.timeout(60)
def test_a_second_serve_on_the_same_ports_fails_with_one_line() -> None:
    from mantagrid.mocap.natnet.pose_sources import StaticPoses
    from mantagrid.mocap.natnet.server import NatNetServer, NatNetServerConfig

    base = free_port_pair()
    first = NatNetServer(StaticPoses(()), NatNetServerConfig(command_port=base, data_port=base + 1))
    with first:
        result = run_cli("mocap", "serve", "--port-base", str(base), "--duration-s", "3")
        assert first.running
    assert (result.returncode, result.stdout) == (2, "")
    assert result.stderr == (
        f"error: cannot start the NatNet server emulator: command port {base} on 127.0.0.1 "
        "is already in use (another emulator or Motive?); stop it or choose other ports\n"
    )

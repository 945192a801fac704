"""``mantagrid mocap decode FILE...``: frames of data out of NatNet payloads and captures.

Each file is a raw NatNet payload (``.bin``: one UDP payload) or a pcap / pcapng capture;
every frame of data is printed as one JSON line (mocap frame). Nothing readable is lost:

- a capture cut short (the usual end of a recording stopped by a crash) gives every whole
  frame, then one warning naming the file and how many bytes of its tail were incomplete;
- a capture damaged in the middle is read on past the damage where the format allows it
  (:mod:`mantagrid.mocap.natnet.pcapfile`), with a warning for each damaged stretch;
- with several files, each one is decoded; one that cannot be read is reported
  (``error: FILE: why``) and the next one is read.

Exit status: 0 when every file was read (a tail cut short only warns); 1 when some data
was lost in the middle of a capture or a packet could not be decoded; 2 when a file could
not be read at all (missing, a directory, empty, neither a capture nor a NatNet packet, or
a capture without traffic on the ports asked for).
"""

from __future__ import annotations

import json
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from mantagrid.errors import CaptureFileError, ConfigError, MantagridError

if TYPE_CHECKING:
    from mantagrid.mocap.natnet.pcap import Capture
    from mantagrid.mocap.natnet.protocol import FrameOfData, Version

DEFAULT_DECODE_VERSION = "3.0"
MAX_DAMAGE_LINES = 5
"""Damaged stretches of one capture warned about one by one; the rest are summed up."""
MAX_PORT_HINTS = 6

PortBaseOption = Annotated[
    int,
    typer.Option("--port-base", help="command port; the data port is this + 1", min=1, max=65534),
]
VersionOption = Annotated[
    str | None,
    typer.Option("--natnet-version", help="NatNet bitstream version, e.g. 3.0 or 4.1"),
]


@dataclass
class _FileResult:
    frames: int = 0
    undecodable: int = 0
    damaged: bool = False


def decode(
    files: Annotated[
        list[Path], typer.Argument(help="NatNet payload files (.bin) or pcap / pcapng captures")
    ],
    natnet_version: VersionOption = None,
    port_base: PortBaseOption = 1510,
) -> None:
    """Print each frame of data as a JSON line (mocap frame: positions, quaternions xyzw).

    Exit 0: all read (a cut tail only warns); 1: damaged data skipped; 2: a file unreadable.
    """
    from mantagrid.mocap.natnet.protocol import Version, is_supported

    option = Version.parse(natnet_version or DEFAULT_DECODE_VERSION)
    if not is_supported(option):
        raise ConfigError(f"unsupported --natnet-version {option} (2.0 to 4.x)")
    unreadable: list[Path] = []
    damaged: list[Path] = []
    undecodable = 0
    for path in files:
        try:
            result = _decode_file(path, option, port_base)
        except MantagridError as exc:
            if len(files) == 1:
                raise
            typer.echo(f"error: {exc}", err=True)
            unreadable.append(path)
            continue
        undecodable += result.undecodable
        if result.damaged:
            damaged.append(path)
    if undecodable:
        typer.echo(f"{undecodable} packet(s) could not be decoded", err=True)
    if damaged:
        names = ", ".join(map(str, damaged))
        typer.echo(f"{len(damaged)} capture(s) damaged in the middle: {names}", err=True)
    if unreadable:
        names = ", ".join(map(str, unreadable))
        raise ConfigError(f"{len(unreadable)} of {len(files)} files could not be read: {names}")
    if undecodable or damaged:
        raise typer.Exit(1)


def _decode_file(path: Path, option: Version, port_base: int) -> _FileResult:
    from mantagrid.mocap.natnet.pcap import parse_capture
    from mantagrid.mocap.natnet.pcapfile import capture_format

    data = _load(path)
    result = _FileResult()
    if capture_format(data) is None:
        if not _looks_like_natnet(data):
            raise CaptureFileError(
                f"{path}: not a capture file: neither pcap nor pcapng (it starts with "
                f"{data[:4].hex()}), nor a NatNet packet"
            )
        _print_frames(path, [data], option, result, single=True)
        typer.echo(f"{path}: {result.frames} frame(s), NatNet {option}", err=True)
        return result
    capture = parse_capture(data, str(path))
    ports = {port_base, port_base + 1}
    payloads = [d.payload for d in capture.datagrams if d.src_port in ports or d.dst_port in ports]
    if capture.datagrams and not payloads:
        _warn_damage(capture)
        raise ConfigError(
            f"{path}: no UDP traffic on ports {port_base} and {port_base + 1} (--port-base "
            f"{port_base}); the capture holds UDP ports {_port_hint(capture)}"
        )
    version = _capture_version(payloads, option)
    _print_frames(path, payloads, version, result, single=False)
    result.damaged = _warn_damage(capture)
    if not capture.datagrams and not capture.damage:
        typer.echo(f"warning: {path}: the capture holds no UDP-over-IPv4 traffic", err=True)
    typer.echo(f"{path}: {result.frames} frame(s), NatNet {version}", err=True)
    return result


def _load(path: Path) -> bytes:
    """The bytes of a file given on the command line, or an error saying why not."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if stat.S_ISDIR(mode):
        raise ConfigError(f"{path}: is a directory")
    whole = stat.S_ISREG(mode) or stat.S_ISFIFO(mode)  # a FIFO: e.g. <(zcat x.pcapng.gz)
    try:
        with path.open("rb") as handle:
            data = handle.read() if whole else handle.read(4)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not data:
        raise CaptureFileError(f"{path}: not a capture file: empty")
    if not whole:
        raise CaptureFileError(f"{path}: not a capture file: not a regular file")
    return data


def _looks_like_natnet(data: bytes) -> bool:
    from mantagrid.mocap.natnet.messages import UNRECOGNIZED_REQUEST_ALT_ID, MessageId
    from mantagrid.mocap.natnet.protocol import peek_message_id

    message_id = peek_message_id(data)
    if message_id is None:
        return False
    return message_id == UNRECOGNIZED_REQUEST_ALT_ID or message_id in set(MessageId)


def _capture_version(payloads: list[bytes], option: Version) -> Version:
    """The NatNet version of the capture's server info, else ``option``."""
    from mantagrid.errors import NatNetDecodeError
    from mantagrid.mocap.natnet.protocol import (
        MessageId,
        ServerInfo,
        decode_packet,
        is_supported,
        peek_message_id,
    )

    for payload in payloads:
        if peek_message_id(payload) != MessageId.SERVERINFO:
            continue
        try:
            info = decode_packet(payload, option)
        except NatNetDecodeError:
            continue
        if isinstance(info, ServerInfo) and is_supported(info.natnet_version):
            return info.natnet_version
    return option


def _print_frames(
    path: Path, payloads: list[bytes], version: Version, result: _FileResult, single: bool
) -> None:
    from mantagrid.errors import NatNetDecodeError
    from mantagrid.mocap.natnet.protocol import (
        FrameOfData,
        MessageId,
        decode_packet,
        peek_message_id,
    )

    for payload in payloads:
        message_id = peek_message_id(payload)
        if message_id != MessageId.FRAMEOFDATA:
            if single:
                typer.echo(f"{path}: {_kind(message_id)}, not a frame of data", err=True)
            continue
        try:
            frame = decode_packet(payload, version)
        except NatNetDecodeError as exc:
            result.undecodable += 1
            typer.echo(f"warning: {path}: {exc}", err=True)
            continue
        if not isinstance(frame, FrameOfData):  # pragma: no cover - the id said frame
            continue
        typer.echo(json.dumps(frame_json(frame)))
        result.frames += 1


def _warn_damage(capture: Capture) -> bool:
    """Warn about each unreadable stretch; True when one was not just a tail cut short."""
    damage = capture.damage
    for item in damage[:MAX_DAMAGE_LINES]:
        typer.echo(f"warning: {capture.name}: {item.describe()}", err=True)
    rest = damage[MAX_DAMAGE_LINES:]
    if rest:
        lost = sum(item.length for item in rest)
        typer.echo(
            f"warning: {capture.name}: {len(rest)} more damaged stretch(es), {lost} byte(s)",
            err=True,
        )
    if capture.incomplete_fragments:
        typer.echo(
            f"warning: {capture.name}: {capture.incomplete_fragments} fragmented IPv4 "
            "datagram(s) with fragments missing (not decoded)",
            err=True,
        )
    return capture.damaged


def _port_hint(capture: Capture) -> str:
    counts = capture.udp_ports().most_common()
    shown = ", ".join(f"{port} ({n} datagram(s))" for port, n in counts[:MAX_PORT_HINTS])
    if len(counts) > MAX_PORT_HINTS:
        shown += f" and {len(counts) - MAX_PORT_HINTS} more"
    pairs = [port for port, _ in counts if port + 1 in dict(counts) and port < 65535]
    return shown + (f"; try --port-base {pairs[0]}" if pairs else "")


def _kind(message_id: int | None) -> str:
    from mantagrid.mocap.natnet.protocol import MessageId

    if message_id is None:
        return "shorter than a NatNet header"
    try:
        return f"NAT_{MessageId(message_id).name}"
    except ValueError:
        return f"unknown message id {message_id}"


def frame_json(frame: FrameOfData) -> dict[str, Any]:
    """The JSON line of one frame: number, timestamp and rigid bodies (mocap frame)."""
    return {
        "frame": frame.frame_number,
        "timestamp": frame.timestamp_s,
        "rigid_bodies": [
            {
                "id": body.id,
                "pos": list(body.position),
                "quat": list(body.quaternion_xyzw),
                "valid": body.valid,
            }
            for body in frame.rigid_bodies
        ],
    }


__all__ = ["DEFAULT_DECODE_VERSION", "decode", "frame_json"]

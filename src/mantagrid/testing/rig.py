"""An emulated rig: nine firmware-in-the-loop boards, the Motive emulator and the world.

A *rig* is what the emulated end-to-end tests and the soak (:mod:`.soak`) run the hardware
backend against, with no hardware:

- nine :class:`~.firmware.EmulatedBoard` processes, A0-A8 on a 2x2 grid, one axis each,
  alternately on a pseudo-terminal and a TCP socket, carriages starting mid-stroke
  (``homing: zero`` at 0.2 m);
- a :class:`~mantagrid.mocap.natnet.server.NatNetServer` on loopback (free ports) that
  streams what a :class:`GatedPoses` lets through;
- a :class:`~.kinematic.KinematicWorld` (the mock's point masses sliding on the surface
  through the heights the boards *measured*, which a :class:`TappedBus` hands it);
- a platform YAML pointing at them, written into the rig's folder and loaded like a real one.

Faults a rig can inject: :class:`Wire` damages chosen frames on the serial lines
(:class:`WireTransport`); :meth:`Rig.unplug` kills a board's process and :meth:`Rig.replug`
starts it again **at the same URL** (the same TCP port; a pty board's URL is a symlink in
the rig's folder, like ``/dev/serial/by-id``, when the rig has ``stable_ports``), with
stall or lost-encoder options if asked; :meth:`GatedPoses.close` drops every mocap frame
(a dropout) until :meth:`GatedPoses.open`; ``rig.world.hide(name)`` takes a rigid body out
of the stream.

:func:`open_rig` is a context manager that starts everything and stops every process and
thread on exit.
"""

from __future__ import annotations

import os
import threading
from collections import defaultdict
from collections.abc import Iterator, Mapping
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from mantagrid.drivers.bus import ActuatorBus, ActuatorState
from mantagrid.drivers.config import HardwareConfig
from mantagrid.drivers.link import SerialTransport, open_serial
from mantagrid.drivers.protocol import parse_request
from mantagrid.errors import HardwareError, NatNetLinkError
from mantagrid.layout import Layout
from mantagrid.mocap.natnet.pose_sources import PushedPoses
from mantagrid.mocap.natnet.protocol import RigidBodyPose
from mantagrid.mocap.natnet.server import NatNetServer, NatNetServerConfig
from mantagrid.mocap.tracker import MocapCalibration
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.hardware.config import HardwarePlatformConfig, load_platform_config
from mantagrid.platform.hardware.platform import HardwarePlatform
from mantagrid.platform.mock import MockConfig
from mantagrid.testing.firmware import EmulatedBoard
from mantagrid.testing.kinematic import KinematicWorld

LAYOUT = Layout(2, 2)
SPHERE = get_object("sphere")
M0 = LAYOUT.module_center(0)
BOARD_IDS = [f"A{i}" for i in range(9)]
# A rigid surface with enough drag that a timed pass stops in the next module (as in the
# mock's reach tests): the world is the mock, not the fabric.
WORLD = MockConfig(drag_per_s=4.0, static_slope=0.02)
LOOPBACK = "127.0.0.1"
START_M = 0.2
"""Where the emulated carriages start (hardware frame): the rest height with ``homing: zero``."""


# ---------------------------------------------------------------------- the wire
class WireTransport:
    """A real transport that records what is written and can damage frames."""

    def __init__(self, inner: SerialTransport, url: str, wire: Wire) -> None:
        self.inner = inner
        self.url = url
        self.wire = wire

    @property
    def timeout(self) -> float | None:
        return self.inner.timeout

    @timeout.setter
    def timeout(self, value: float | None) -> None:
        self.inner.timeout = value

    @property
    def in_waiting(self) -> int:
        return self.inner.in_waiting

    def read(self, size: int = 1) -> bytes:
        if self.url in self.wire.interrupt_reads:
            self.wire.interrupt_reads.discard(self.url)
            raise KeyboardInterrupt  # Ctrl-C while waiting for this board's reply
        data = self.inner.read(size)
        damage = self.wire.damage_reads.get(self.url)
        if data and damage and damage[0] > 0 and data[:1] not in (b"\n", b"*"):
            damage[0] -= 1
            data = bytes([data[0] ^ 0x01]) + data[1:]  # one bit flipped in a reply
        return data

    def write(self, data: bytes, /) -> int | None:
        size = len(data)
        frames = self.wire.written[self.url]
        frames.append(data)
        damage = self.wire.damage_writes.get(self.url, {})
        how = damage.pop(len(frames), None)
        if how == "corrupt":
            data = data[:2] + (b"X" if data[2:3] != b"X" else b"Y") + data[3:]
        elif how == "truncate":
            data = data[: len(data) // 2]
        self.inner.write(data)
        return size

    def reset_input_buffer(self) -> None:
        self.inner.reset_input_buffer()

    def close(self) -> None:
        self.inner.close()


@dataclass
class Wire:
    """Every frame written, per port; damage to apply to given writes and reads."""

    written: dict[str, list[bytes]] = field(default_factory=lambda: defaultdict(list))
    damage_writes: dict[str, dict[int, str]] = field(default_factory=dict)
    """url -> {write number (1-based, counted since the port was first opened): how}."""
    damage_reads: dict[str, list[int]] = field(default_factory=dict)
    """url -> [how many read chunks still to damage]."""
    interrupt_reads: set[str] = field(default_factory=set)
    """urls whose next read raises KeyboardInterrupt."""
    keep_frames: bool = True
    """False: count the frames written but keep only the last few (long soaks)."""

    def factory(self, url: str, baud: int, timeout: float) -> SerialTransport:
        return WireTransport(open_serial(url, baud, timeout), url, self)

    def commands(self, url: str, since: int = 0) -> list[str]:
        out = []
        for frame in self.written[url][since:]:
            try:
                out.append(parse_request(frame).command)
            except Exception:
                out.append("?")
        return out

    def damage_next_writes(self, url: str, how: Mapping[int, str]) -> None:
        """Damage the ``n``-th next write to ``url`` for each ``n: how`` (1 = the next)."""
        sent = len(self.written[url])
        self.damage_writes[url] = {sent + n: kind for n, kind in how.items()}


class _CountingFrames(list[bytes]):
    """A frame list that counts every append but keeps no frames (long soaks)."""

    def __init__(self) -> None:
        super().__init__()
        self.total = 0

    def append(self, frame: bytes, /) -> None:
        self.total += 1

    def __len__(self) -> int:
        return self.total


def lean_wire() -> Wire:
    """A :class:`Wire` that counts the frames written instead of keeping them."""
    return Wire(written=defaultdict(_CountingFrames), keep_frames=False)


class TappedBus(ActuatorBus):
    """A real bus that tells the world every height it reads (the fabric follows them)."""

    def __init__(self, config: HardwareConfig, world: KinematicWorld, wire: Wire) -> None:
        super().__init__(config, transport_factory=wire.factory)
        self.world = world

    def read_states(self) -> dict[int, ActuatorState]:
        states = super().read_states()
        self.world.set_heights({a: s.height_m for a, s in states.items()})
        return states


# ---------------------------------------------------------------------- the mocap gate
class GatedPoses:
    """The server's pose source: the world's poses, or no frame at all while closed."""

    def __init__(self, inner: PushedPoses) -> None:
        self.inner = inner
        self._open = threading.Event()
        self._open.set()
        self.dropped = 0
        """Frames not sent because the gate was closed."""

    @property
    def is_open(self) -> bool:
        return self._open.is_set()

    def close(self) -> None:
        """Drop every frame from now on (Motive stopped, the network down)."""
        self._open.clear()

    def open(self) -> None:
        self._open.set()

    def __call__(self, t: float) -> tuple[RigidBodyPose, ...]:
        if not self._open.is_set():
            self.dropped += 1
            # the server sends no frame when its source raises (and counts it)
            raise NatNetLinkError("mocap dropout (injected)")
        return self.inner(t)


# ---------------------------------------------------------------------- the rig
Transport = Literal["pty", "tcp"]


@dataclass
class Rig:
    """A running rig (see the module docstring); :func:`open_rig` makes one."""

    boards: list[EmulatedBoard]
    server: NatNetServer
    world: KinematicWorld
    path: Path
    """The platform YAML."""
    wire: Wire = field(default_factory=Wire)
    gate: GatedPoses | None = None
    links: dict[str, Path] = field(default_factory=dict)
    """board id -> the stable symlink its YAML port names (pty boards of ``stable_ports``)."""
    executable: Path | None = None
    replugs: int = 0

    def config(self) -> HardwarePlatformConfig:
        return load_platform_config(self.path)

    def url(self, board_id: str) -> str:
        """The port the platform YAML names for ``board_id``."""
        if board_id in self.links:
            return str(self.links[board_id])
        return self.board(board_id).url

    def board(self, board_id: str) -> EmulatedBoard:
        return self.boards[BOARD_IDS.index(board_id)]

    def platform(self, **kw: Any) -> HardwarePlatform:
        return HardwarePlatform(
            LAYOUT,
            self.config(),
            bus_factory=lambda cfg: TappedBus(cfg, self.world, self.wire),
            **kw,
        )

    def place(self, *objects: PlacedObject) -> Scene:
        scene = Scene(objects or (PlacedObject(SPHERE, *M0),))
        self.world.reset(scene)
        return scene

    # ------------------------------------------------------------------ unplug, replug
    def unplug(self, board_id: str) -> None:
        """Kill the board's process at once (its USB cable pulled)."""
        self.board(board_id).kill()

    def replug(
        self,
        board_id: str,
        *,
        stall: float | None = None,
        lost_encoder_after_s: float | None = None,
    ) -> EmulatedBoard:
        """Stop the board's process (if running) and start a new one at the same URL.

        ``stall``: hardware height (m) above which the new board's upward steps are lost;
        ``lost_encoder_after_s``: its encoder stops answering this long after it starts.
        """
        index = BOARD_IDS.index(board_id)
        old = self.boards[index]
        transport: Transport = old.transport
        if transport == "pty" and board_id not in self.links:
            raise HardwareError(
                f"board {board_id} is on a pty without a stable link: open the rig with "
                "stable_ports=True to replug it at the same URL"
            )
        port = int(old.url.rsplit(":", 1)[1]) if transport == "tcp" else 0
        old.close()
        new = _board(
            board_id,
            transport,
            self.executable,
            tcp_port=port,
            stall=stall,
            lost_encoder_after_s=lost_encoder_after_s,
        )
        new.start()
        self.boards[index] = new
        if board_id in self.links:
            _link(self.links[board_id], new.url)
        self.replugs += 1
        return new


def _board(
    board_id: str,
    transport: Transport,
    executable: Path | None,
    *,
    tcp_port: int = 0,
    stall: float | None = None,
    lost_encoder_after_s: float | None = None,
) -> EmulatedBoard:
    return EmulatedBoard(
        board_id,
        axes=1,
        transport=transport,
        tcp_port=tcp_port,
        start_m={0: START_M},
        stall=None if stall is None else {0: stall},
        lost_encoder=None if lost_encoder_after_s is None else {0: lost_encoder_after_s},
        executable=executable,
    )


def _close_all(boards: list[EmulatedBoard]) -> None:
    for board in boards:
        board.close()


def _link(link: Path, target: str) -> None:
    """Point ``link`` at ``target`` atomically (as udev does for /dev/serial/by-id)."""
    partial = link.with_name(f".{link.name}.{os.getpid()}")
    partial.unlink(missing_ok=True)
    partial.symlink_to(target)
    os.replace(partial, link)


def rig_yaml(ports: Mapping[str, str], server: NatNetServer, **platform: Any) -> dict[str, Any]:
    """The platform YAML of a rig: ``ports`` maps board id -> port, in board order."""
    return {
        "boards": [
            {"id": board_id, "port": port, "axes": {0: {"actuator": i}}}
            for i, (board_id, port) in enumerate(ports.items())
        ],
        "timeouts": {"ready_s": 2.0, "reply_s": 0.5, "retries": 2},
        "watchdog_s": 0.5,
        "poll_rate_hz": 20,
        "mocap": {
            "server_address": LOOPBACK,
            "local_address": LOOPBACK,
            "command_port": server.command_port,
            "data_port": server.data_port,
            "objects": {"sphere": 1},
            "staleness_limit_s": 0.2,
        },
        "platform": {
            "grid": "2x2",
            "homing": "zero",
            "zero_position_m": START_M,  # the emulated carriages start mid-stroke: rest height
            "level_timeout_s": 5.0,
            **platform,
        },
    }


@contextmanager
def open_rig(
    folder: Path,
    emulator: Path | None = None,
    *,
    stall: Mapping[str, float] | None = None,
    stable_ports: bool = False,
    wire: Wire | None = None,
    **platform: Any,
) -> Iterator[Rig]:
    """Start a rig whose YAML is ``folder/platform.yaml``; stop everything on exit.

    ``stall``: board id -> hardware height above which that board's upward steps are lost.
    ``stable_ports``: pty boards are named by a symlink in ``folder`` (replug keeps the URL).
    ``platform``: overrides of the YAML's ``platform`` section.
    """
    folder.mkdir(parents=True, exist_ok=True)
    poses = PushedPoses()
    gate = GatedPoses(poses)
    links: dict[str, Path] = {}
    with ExitStack() as stack:
        boards: list[EmulatedBoard] = []
        # the list is closed on exit even after a replug swapped its entries
        stack.callback(_close_all, boards)
        for i, board_id in enumerate(BOARD_IDS):
            transport: Transport = "pty" if i % 2 == 0 else "tcp"
            board = _board(
                board_id,
                transport,
                emulator,
                stall=stall.get(board_id) if stall else None,
            )
            boards.append(board)
            board.start()
            if stable_ports and transport == "pty":
                links[board_id] = folder / f"tty{board_id}"
                _link(links[board_id], board.url)
        server = NatNetServer(gate, NatNetServerConfig(host=LOOPBACK, command_port=0, data_port=0))
        stack.enter_context(server)
        world = KinematicWorld(LAYOUT, poses, {"sphere": 1}, MocapCalibration(), config=WORLD)
        stack.enter_context(world)
        ports = {b.board_id: str(links.get(b.board_id, b.url)) for b in boards}
        path = folder / "platform.yaml"
        path.write_text(yaml.safe_dump(rig_yaml(ports, server, **platform)))
        yield Rig(
            boards,
            server,
            world,
            path,
            wire=wire or Wire(),
            gate=gate,
            links=links,
            executable=emulator,
        )

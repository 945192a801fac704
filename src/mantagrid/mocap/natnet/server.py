"""A NatNet server emulator: answers like Motive and streams frames from a pose source.

On the command port it answers NAT_CONNECT and NAT_DISCOVERY with NAT_SERVERINFO,
NAT_REQUEST_MODELDEF with NAT_MODELDEF, NAT_ECHOREQUEST with NAT_ECHORESPONSE,
NAT_REQUEST_FRAMEOFDATA with the current frame, a few text requests (``FrameRate``,
``UnitsToMillimeters``, ``Bitstream``; any other text gets result code 0) and anything
else with NAT_UNRECOGNIZED_REQUEST. It streams NAT_FRAMEOFDATA at ``rate_hz`` (120 Hz
by default) either to every client that connected (unicast, to the address the
NAT_CONNECT came from, as Motive does) or to a multicast group.

Poses come from a *pose source*: any callable ``t -> sequence of RigidBodyPose`` (``t`` in
seconds since the server started, mocap frame: Motive's Y up). Ready-made ones are in
:mod:`mantagrid.mocap.natnet.pose_sources`.

:meth:`NatNetServer.start` / :meth:`NatNetServer.stop` run it in a thread;
:meth:`NatNetServer.serve_forever` blocks (Ctrl-C stops it cleanly).
"""

from __future__ import annotations

import errno
import math
import selectors
import socket
import threading
import time
from dataclasses import dataclass, field
from types import TracebackType

from mantagrid.errors import ConfigError, NatNetDecodeError, NatNetEncodeError, NatNetLinkError
from mantagrid.mocap.natnet.pose_sources import PoseSource
from mantagrid.mocap.natnet.protocol import (
    ConnectionInfo,
    ConnectRequest,
    Disconnect,
    DiscoveryRequest,
    EchoRequest,
    EchoResponse,
    FrameOfData,
    KeepAlive,
    Message,
    ModelDefinitions,
    Request,
    RequestFrameOfData,
    RequestModelDefinitions,
    Response,
    RigidBodyDescription,
    ServerInfo,
    UnrecognizedRequest,
    Version,
    decode_packet,
    encode_packet,
    is_supported,
)

EMULATED_VERSIONS = (Version(3, 0), Version(3, 1), Version(4, 0), Version(4, 1))
"""The bitstream versions the emulator is tested with (Motive 2.x: 3.x, Motive 3.x: 4.x)."""

DEFAULT_EMULATED_VERSION = Version(4, 1)
DEFAULT_APP_VERSION = Version(3, 1)
"""What the emulator says it is by default: Motive 3.1 streaming NatNet 4.1."""

_RECV_BYTES = 65535
_MAX_CATCH_UP_PERIODS = 5


# ---------------------------------------------------------------- the server
@dataclass(frozen=True)
class NatNetServerConfig:
    """Ports, transport and what the emulator says it is."""

    host: str = "127.0.0.1"
    """Address the command socket binds to (0.0.0.0: every interface)."""
    command_port: int = 1510
    """0: a free port (see :attr:`NatNetServer.command_port`)."""
    data_port: int = 1511
    """Unicast: the port frames are sent from; multicast: the group's port. 0: a free port."""
    multicast_group: str | None = None
    """None: unicast to connected clients."""
    multicast_interface: str = "127.0.0.1"
    multicast_ttl: int = 1
    version: Version = DEFAULT_EMULATED_VERSION
    rate_hz: float = 120.0
    app_name: str = "Motive"
    app_version: Version = DEFAULT_APP_VERSION
    client_timeout_s: float | None = None
    """Stop streaming to a unicast client silent (no keepalive) for this long; None: never."""

    def __post_init__(self) -> None:
        for name in ("host", "multicast_interface"):
            address = getattr(self, name)
            try:
                socket.inet_aton(address)
            except OSError:
                raise ConfigError(f"{name} {address!r} is not an IPv4 address") from None
        for name in ("command_port", "data_port"):
            if not 0 <= getattr(self, name) <= 65535:
                raise ConfigError(f"{name} {getattr(self, name)} out of range (0 to 65535)")
        if self.multicast_group is not None:
            try:
                first = socket.inet_aton(self.multicast_group)[0]
            except OSError:
                first = 0
            if not 224 <= first <= 239:
                raise ConfigError(f"{self.multicast_group!r} is not an IPv4 multicast group")
        if not is_supported(self.version):
            raise ConfigError(f"unsupported NatNet version {self.version}")
        if not (math.isfinite(self.rate_hz) and 0.1 <= self.rate_hz <= 2000.0):
            raise ConfigError(f"rate_hz must be 0.1 to 2000, got {self.rate_hz}")
        if not 0 <= self.multicast_ttl <= 255:
            raise ConfigError(f"multicast_ttl must be 0 to 255, got {self.multicast_ttl}")


@dataclass
class _Client:
    address: tuple[str, int]
    last_heard: float


@dataclass
class ServerStats:
    """What the emulator did (read while it runs, or after :meth:`NatNetServer.stop`)."""

    frames_sent: int = 0
    """Frames built and sent (one per period, whatever the number of receivers)."""
    packets_sent: int = 0
    requests: int = 0
    bad_packets: int = 0
    send_errors: int = 0
    source_errors: int = 0
    last_source_error: str | None = None
    clients: list[tuple[str, int]] = field(default_factory=list)


CLOCK_FREQUENCY_HZ = 1_000_000_000
"""The emulator's high-resolution clock is ``time.monotonic_ns`` (ticks are nanoseconds)."""


class NatNetServer:
    """The emulator (see the module docstring)."""

    def __init__(
        self,
        source: PoseSource,
        config: NatNetServerConfig | None = None,
        *,
        model_definitions: ModelDefinitions | None = None,
    ) -> None:
        self.config = config or NatNetServerConfig()
        self.source = source
        self._model_definitions = model_definitions
        self.stats = ServerStats()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._command: socket.socket | None = None
        self._data: socket.socket | None = None
        self._clients: dict[tuple[str, int], _Client] = {}
        self._command_port = self.config.command_port
        self._data_port = self.config.data_port
        self._frame_number = 0
        self._t0 = 0.0
        self._last_frame: FrameOfData | None = None

    # ------------------------------------------------------------------ lifecycle
    @property
    def command_port(self) -> int:
        """The bound command port (the real one when the configuration said 0)."""
        return self._command_port

    @property
    def data_port(self) -> int:
        """The data port announced in the server info."""
        return self._data_port

    @property
    def version(self) -> Version:
        return self.config.version

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Bind the sockets and start streaming in a background thread."""
        if self._thread is not None:
            raise NatNetLinkError("the NatNet server emulator is already running")
        try:
            self._open_sockets()
        except BaseException:
            self._close_sockets()
            raise
        if self._model_definitions is None:
            self._model_definitions = self._default_model_definitions()
        self._stop.clear()
        self._t0 = time.monotonic()
        self._thread = threading.Thread(target=self._run, name="natnet-server", daemon=True)
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        """Stop streaming, join the thread and close the sockets (idempotent)."""
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout_s)
        self._close_sockets()

    def serve_forever(self, duration_s: float | None = None) -> None:
        """Run until ``duration_s`` has passed (None: until Ctrl-C), then stop cleanly.

        Starts the server unless :meth:`start` already did.
        """
        if self._thread is None:
            self.start()
        deadline = None if duration_s is None else time.monotonic() + duration_s
        try:
            while self.running:
                if deadline is not None:
                    left = deadline - time.monotonic()
                    if left <= 0.0:
                        break
                    self._stop.wait(min(left, 0.2))
                else:
                    self._stop.wait(0.2)
        except KeyboardInterrupt:
            pass
        finally:
            self.stop()

    def __enter__(self) -> NatNetServer:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.stop()

    def _open_sockets(self) -> None:
        """Bind the command socket exclusively, then the data socket.

        The command socket takes no address reuse (and ``SO_EXCLUSIVEADDRUSE`` on Windows):
        with reuse, a second server on the same port binds silently and the OS hands it
        every request. The unicast data socket only sends frames, from the data port; it
        allows address reuse so that it can share that port with NatNet clients on the
        same host listening to it (they bind it with reuse, several at once). The multicast
        data socket sends from a free port.
        """
        cfg = self.config
        try:
            self._command = command = _udp_socket()
            _exclusive(command)
            self._command_port = _bind(command, cfg.host, cfg.command_port, "command")
            command.setblocking(False)
            self._data = data = _udp_socket()
            if cfg.multicast_group is None:
                data.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                self._data_port = _bind(data, cfg.host, cfg.data_port, "data")
            else:
                _bind(data, cfg.host, 0, "data")
                data.setsockopt(
                    socket.IPPROTO_IP,
                    socket.IP_MULTICAST_IF,
                    socket.inet_aton(cfg.multicast_interface),
                )
                data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, cfg.multicast_ttl)
                data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
                self._data_port = cfg.data_port or _free_udp_port(cfg.host)
            data.setblocking(False)
        except OSError as exc:
            raise NatNetLinkError(
                f"cannot open the NatNet emulator's sockets on {cfg.host} "
                f"(command port {cfg.command_port}, data port {cfg.data_port}): "
                f"{exc.strerror or exc}"
            ) from None

    def _close_sockets(self) -> None:
        for sock in (self._command, self._data):
            if sock is not None:
                sock.close()
        self._command = self._data = None

    def _default_model_definitions(self) -> ModelDefinitions:
        describe = getattr(self.source, "descriptions", None)
        if callable(describe):
            return ModelDefinitions(tuple(describe()))
        try:
            first = self.source(0.0)
        except Exception:
            first = ()
        return ModelDefinitions(
            tuple(RigidBodyDescription(f"RigidBody{body.id}", body.id) for body in first)
        )

    # ------------------------------------------------------------------ what it sends
    def server_info(self) -> ServerInfo:
        """The NAT_SERVERINFO this server answers with."""
        cfg = self.config
        connection = None
        if cfg.version.major >= 3:
            connection = ConnectionInfo(
                CLOCK_FREQUENCY_HZ,
                self._data_port,
                cfg.multicast_group is not None,
                cfg.multicast_group or "0.0.0.0",
            )
        return ServerInfo(cfg.app_name, cfg.app_version, cfg.version, connection)

    @property
    def model_definitions(self) -> ModelDefinitions:
        return self._model_definitions or self._default_model_definitions()

    def clients(self) -> list[tuple[str, int]]:
        """The unicast clients frames are sent to."""
        with self._lock:
            return list(self._clients)

    def _build_frame(self, now: float) -> FrameOfData | None:
        t = now - self._t0
        try:
            bodies = tuple(self.source(t))
        except Exception as exc:  # a broken source must not kill the stream thread
            with self._lock:
                self.stats.source_errors += 1
                self.stats.last_source_error = f"{type(exc).__name__}: {exc}"
            return None
        ticks = time.monotonic_ns()
        self._frame_number += 1
        return FrameOfData(
            frame_number=self._frame_number,
            timestamp_s=t,
            rigid_bodies=bodies,
            camera_mid_exposure_ticks=ticks,
            camera_data_received_ticks=ticks,
            transmit_ticks=ticks,
        )

    # ------------------------------------------------------------------ the thread
    def _run(self) -> None:
        period = 1.0 / self.config.rate_hz
        selector = selectors.DefaultSelector()
        command = self._command
        assert command is not None
        selector.register(command, selectors.EVENT_READ)
        next_frame = time.monotonic()
        try:
            while not self._stop.is_set():
                wait = max(0.0, min(next_frame - time.monotonic(), 0.05))
                if selector.select(wait):
                    self._drain(command)
                now = time.monotonic()
                if now >= next_frame:
                    self._stream(now)
                    next_frame += period
                    if now - next_frame > _MAX_CATCH_UP_PERIODS * period:
                        next_frame = now + period  # fell behind (a stall): do not burst
        finally:
            selector.close()

    def _stream(self, now: float) -> None:
        frame = self._build_frame(now)
        if frame is None:
            return
        try:
            packet = encode_packet(frame, self.config.version)
        except NatNetEncodeError as exc:
            with self._lock:
                self.stats.source_errors += 1
                self.stats.last_source_error = str(exc)
            return
        self._last_frame = frame
        cfg = self.config
        if cfg.multicast_group is not None:
            targets = [(cfg.multicast_group, self._data_port)]
        else:
            with self._lock:
                if cfg.client_timeout_s is not None:
                    limit = now - cfg.client_timeout_s
                    for address in [a for a, c in self._clients.items() if c.last_heard < limit]:
                        del self._clients[address]
                targets = list(self._clients)
        sent = 0
        errors = 0
        data = self._data
        for target in targets:
            try:
                if data is not None:
                    data.sendto(packet, target)
                    sent += 1
            except OSError:
                errors += 1  # the client went away (ICMP port unreachable), a full buffer...
        with self._lock:
            self.stats.frames_sent += 1
            self.stats.packets_sent += sent
            self.stats.send_errors += errors
            self.stats.clients = list(self._clients)

    def _drain(self, sock: socket.socket) -> None:
        for _ in range(64):
            try:
                data, address = sock.recvfrom(_RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            self._handle(data, (str(address[0]), int(address[1])))

    def _reply(self, message: Message, address: tuple[str, int]) -> None:
        sock = self._command
        if sock is None:
            return
        try:
            sock.sendto(encode_packet(message, self.config.version), address)
        except (OSError, NatNetEncodeError):
            with self._lock:
                self.stats.send_errors += 1

    def _handle(self, data: bytes, address: tuple[str, int]) -> None:
        try:
            message = decode_packet(data, self.config.version)
        except NatNetDecodeError:
            with self._lock:
                self.stats.bad_packets += 1
            return
        now = time.monotonic()
        with self._lock:
            self.stats.requests += 1
        if isinstance(message, ConnectRequest):
            with self._lock:
                self._clients[address] = _Client(address, now)
            self._reply(self.server_info(), address)
        elif isinstance(message, DiscoveryRequest):
            self._reply(self.server_info(), address)
        elif isinstance(message, KeepAlive):
            with self._lock:
                self._clients[address] = _Client(address, now)
        elif isinstance(message, Disconnect):
            with self._lock:
                self._clients.pop(address, None)
        elif isinstance(message, RequestModelDefinitions):
            self._reply(self.model_definitions, address)
        elif isinstance(message, RequestFrameOfData):
            frame = self._last_frame or self._build_frame(now)
            if frame is not None:
                self._reply(frame, address)
        elif isinstance(message, EchoRequest):
            self._reply(EchoResponse(message.timestamp, time.monotonic_ns()), address)
        elif isinstance(message, Request):
            self._reply(self._answer(message.command), address)
        else:
            self._reply(UnrecognizedRequest(), address)

    def _answer(self, command: str) -> Response:
        name, _, argument = command.partition(",")
        name = name.strip()
        if name == "FrameRate":
            return Response.from_float(self.config.rate_hz)
        if name == "UnitsToMillimeters":
            return Response.from_float(1000.0)
        if name == "Bitstream":
            v = self.config.version
            if not argument:
                return Response(text=f"Bitstream,{v.major}.{v.minor}")
            return Response(code=0 if argument.strip() == f"{v.major}.{v.minor}" else -1)
        return Response(code=0)


_ADDRESS_IN_USE = {errno.EADDRINUSE, getattr(errno, "WSAEADDRINUSE", errno.EADDRINUSE)}
_ADDRESS_IN_USE |= {getattr(errno, "WSAEACCES", errno.EADDRINUSE)}  # Windows: held exclusively


def _udp_socket() -> socket.socket:
    return socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)


def _exclusive(sock: socket.socket) -> None:
    """No other socket may bind this one's address, even with reuse (Windows only)."""
    option = getattr(socket, "SO_EXCLUSIVEADDRUSE", None)
    if option is not None:  # pragma: no cover - Windows
        sock.setsockopt(socket.SOL_SOCKET, option, 1)


def _bind(sock: socket.socket, host: str, port: int, role: str) -> int:
    """Bind ``sock`` to ``host:port``; the port bound, or a one-line error saying why not."""
    try:
        sock.bind((host, port))
    except OSError as exc:
        if exc.errno in _ADDRESS_IN_USE:
            raise NatNetLinkError(
                f"cannot start the NatNet server emulator: {role} port {port} on {host} is "
                "already in use (another emulator or Motive?); stop it or choose other ports"
            ) from None
        raise NatNetLinkError(
            f"cannot start the NatNet server emulator: cannot bind its {role} socket to "
            f"{host}:{port}: {exc.strerror or exc}"
        ) from None
    bound: int = sock.getsockname()[1]
    return bound


def _free_udp_port(host: str) -> int:
    """A UDP port that is free right now on ``host``."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.bind((host, 0))
        port: int = probe.getsockname()[1]
        return port
    finally:
        probe.close()

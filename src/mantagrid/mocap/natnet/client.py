"""A NatNet client: the command socket, unicast or multicast data, a receiver thread.

:meth:`NatNetClient.connect` opens the sockets, starts the receiver thread, sends
NAT_CONNECT (again every 0.25 s) until NAT_SERVERINFO arrives and learns the bitstream
version from it (unless the configuration fixes one). Then
:meth:`~NatNetClient.request_model_definitions`, :meth:`~NatNetClient.echo` and
:meth:`~NatNetClient.send_request` ask the server over the command socket, and
:meth:`~NatNetClient.latest_frame` / :meth:`~NatNetClient.wait_for_frame` give frames.

Transport (as Motive does it):

- **multicast** (``multicast_group`` set): frames come to the group on ``data_port``; the
  data socket joins the group with ``IP_ADD_MEMBERSHIP`` on the interface
  ``local_address`` (127.0.0.1 by default, for a server on the same machine);
- **unicast**: the server sends frames to the address the client connected from (the
  command socket), and the client sends NAT_KEEPALIVE every ``keepalive_interval_s``.

Frames are accepted on either socket. Every wait has a timeout (:class:`NatNetLinkError` when
it runs out), and :meth:`~NatNetClient.close` stops and joins the thread.
"""

from __future__ import annotations

import collections
import contextlib
import selectors
import socket
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType
from typing import TypeVar

from mantagrid.errors import ConfigError, NatNetDecodeError, NatNetError, NatNetLinkError
from mantagrid.mocap.natnet.protocol import (
    ConnectRequest,
    EchoRequest,
    EchoResponse,
    FrameOfData,
    KeepAlive,
    Message,
    MessageId,
    ModelDefinitions,
    Request,
    RequestModelDefinitions,
    Response,
    RigidBodyPose,
    ServerInfo,
    UnrecognizedRequest,
    Version,
    decode_packet,
    encode_packet,
    is_supported,
    peek_message_id,
)

DEFAULT_COMMAND_PORT = 1510
DEFAULT_DATA_PORT = 1511
DEFAULT_MULTICAST_GROUP = "239.255.42.99"
_COMMAND_VERSION = Version(3, 0)
"""Command-channel messages do not depend on the bitstream version; any supported one reads them."""
_CONNECT_RETRY_S = 0.25
_RECV_BYTES = 65535
_T = TypeVar("_T")


def _check_port(name: str, port: int, allow_zero: bool = False) -> None:
    low = 0 if allow_zero else 1
    if not low <= port <= 65535:
        raise ConfigError(f"{name} {port} out of range ({low} to 65535)")


def _check_ipv4(name: str, address: str) -> None:
    try:
        socket.inet_aton(address)
    except OSError:
        raise ConfigError(f"{name} {address!r} is not an IPv4 address") from None


@dataclass(frozen=True)
class NatNetClientConfig:
    """Where the server is and how frames come (see the module docstring)."""

    server_address: str = "127.0.0.1"
    local_address: str = "127.0.0.1"
    """The interface to bind and to join the multicast group on (your NIC's IP on a LAN)."""
    command_port: int = DEFAULT_COMMAND_PORT
    data_port: int = DEFAULT_DATA_PORT
    multicast_group: str | None = None
    """None: unicast; otherwise the group Motive streams to (Motive's default 239.255.42.99)."""
    version: Version | None = None
    """The bitstream version; None: the one the server's NAT_SERVERINFO announces."""
    connect_timeout_s: float = 2.0
    request_timeout_s: float = 1.0
    keepalive_interval_s: float = 1.0
    poll_interval_s: float = 0.05
    receive_buffer_bytes: int = 1 << 20

    def __post_init__(self) -> None:
        _check_ipv4("server address", self.server_address)
        _check_ipv4("local address", self.local_address)
        _check_port("command port", self.command_port)
        _check_port("data port", self.data_port)
        if self.multicast_group is not None:
            _check_ipv4("multicast group", self.multicast_group)
            if not 224 <= int(self.multicast_group.split(".")[0]) <= 239:
                raise ConfigError(f"{self.multicast_group} is not a multicast address")
        if self.version is not None and not is_supported(self.version):
            raise ConfigError(f"unsupported NatNet version {self.version}")
        for name in ("connect_timeout_s", "request_timeout_s", "keepalive_interval_s"):
            value = getattr(self, name)
            if not 0.0 < value <= 600.0:
                raise ConfigError(f"{name} must be in (0, 600] s, got {value}")
        if not 0.001 <= self.poll_interval_s <= 1.0:
            raise ConfigError(
                f"poll_interval_s must be in [0.001, 1] s, got {self.poll_interval_s}"
            )


@dataclass(frozen=True, slots=True)
class ReceivedFrame:
    """A frame and when it arrived (the client's clock, by default ``time.monotonic``)."""

    frame: FrameOfData
    received_at_s: float
    source: tuple[str, int]


@dataclass(frozen=True, slots=True)
class TrackedSighting:
    """The last frame in which a rigid body was tracked (its params' valid bit set)."""

    pose: RigidBodyPose
    frame_number: int
    received_at_s: float


@dataclass(frozen=True, slots=True)
class EchoResult:
    """An echo round trip and the server's clock when the request arrived."""

    round_trip_s: float
    server_ticks: int


FrameCallback = Callable[[ReceivedFrame], None]


class NatNetClient:
    """Talks to one NatNet server (Motive or :class:`~.server.NatNetServer`)."""

    def __init__(
        self,
        config: NatNetClientConfig | None = None,
        *,
        clock: Callable[[], float] = time.monotonic,
        on_frame: FrameCallback | None = None,
    ) -> None:
        self.config = config or NatNetClientConfig()
        self._clock = clock
        self._on_frame = on_frame
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._command: socket.socket | None = None
        self._data: socket.socket | None = None
        self._closed = False
        self._version: Version | None = self.config.version
        self._server_info: ServerInfo | None = None
        self._model_definitions: ModelDefinitions | None = None
        self._model_generation = 0
        self._responses: collections.deque[Response | UnrecognizedRequest] = collections.deque(
            maxlen=16
        )
        self._echoes: dict[int, tuple[EchoResponse, float]] = {}
        self._latest: ReceivedFrame | None = None
        self._tracked: dict[int, TrackedSighting] = {}
        self._frames_received = 0
        self._frames_dropped = 0
        self._decode_errors = 0
        self._last_decode_error: NatNetDecodeError | None = None
        self._callback_errors = 0
        self._last_callback_error: Exception | None = None
        self._echo_counter = 0

    # ------------------------------------------------------------------ lifecycle
    def open(self) -> None:
        """Open the sockets and start the receiver thread (idempotent)."""
        if self._closed:
            raise NatNetLinkError("NatNet client is closed")
        if self._thread is not None:
            return
        cfg = self.config
        try:
            command = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        except OSError as exc:
            raise NatNetLinkError(f"cannot create the NatNet command socket: {exc}") from None
        data: socket.socket | None = None
        try:
            command.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, cfg.receive_buffer_bytes)
            command.bind((cfg.local_address, 0))
            command.setblocking(False)
            if cfg.multicast_group is not None:
                data = self._open_multicast(cfg.multicast_group)
        except OSError as exc:
            command.close()
            raise NatNetLinkError(
                f"cannot open the NatNet sockets on {cfg.local_address}: {exc}"
            ) from None
        except NatNetLinkError:
            command.close()
            raise
        self._command, self._data = command, data
        self._stop.clear()
        self._thread = threading.Thread(
            target=self._run, name="natnet-client-receiver", daemon=True
        )
        self._thread.start()

    def _open_multicast(self, group: str) -> socket.socket:
        cfg = self.config
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if hasattr(socket, "SO_REUSEPORT"):
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, cfg.receive_buffer_bytes)
            # Binding to the group filters out other traffic on the port (not on Windows).
            sock.bind(("" if sys.platform == "win32" else group, cfg.data_port))
            membership = socket.inet_aton(group) + socket.inet_aton(cfg.local_address)
            try:
                sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, membership)
            except OSError as exc:
                raise NatNetLinkError(
                    f"cannot join multicast group {group} on interface {cfg.local_address}: {exc}"
                ) from None
            sock.setblocking(False)
        except BaseException:
            sock.close()
            raise
        return sock

    def close(self, timeout_s: float = 2.0) -> None:
        """Stop the receiver thread, join it and close the sockets (idempotent)."""
        self._closed = True
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout_s)
        for sock in (self._command, self._data):
            if sock is not None:
                sock.close()
        self._command = self._data = None
        with self._cond:
            self._cond.notify_all()

    def __enter__(self) -> NatNetClient:
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def is_open(self) -> bool:
        return self._thread is not None and not self._closed

    # ------------------------------------------------------------------ requests
    def send(self, message: Message) -> None:
        """Send a command-channel message to the server's command port."""
        sock = self._command
        if sock is None:
            raise NatNetLinkError("NatNet client is not open (call open() or connect())")
        packet = encode_packet(message, self._version or _COMMAND_VERSION)
        address = (self.config.server_address, self.config.command_port)
        try:
            sock.sendto(packet, address)
        except OSError as exc:
            raise NatNetLinkError(f"cannot send to the NatNet server at {address}: {exc}") from None

    def connect(self, timeout_s: float | None = None) -> ServerInfo:
        """Handshake: NAT_CONNECT until NAT_SERVERINFO arrives; returns the server info."""
        self.open()
        timeout = self.config.connect_timeout_s if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout
        hello = ConnectRequest("mantagrid", Version(0, 1), self.config.version or Version(4, 1))
        while True:
            self.send(hello)
            with self._cond:
                retry_at = min(deadline, time.monotonic() + _CONNECT_RETRY_S)
                info = self._wait(lambda: self._server_info, retry_at)
            if info is not None:
                break
            if time.monotonic() >= deadline:
                cfg = self.config
                raise NatNetLinkError(
                    f"no NatNet server answered at {cfg.server_address}:{cfg.command_port} "
                    f"within {timeout:g} s"
                )
        if not is_supported(self.version or info.natnet_version):
            raise NatNetLinkError(f"the server streams NatNet {info.natnet_version}, not supported")
        return info

    def request_model_definitions(self, timeout_s: float | None = None) -> ModelDefinitions:
        """Ask for NAT_MODELDEF and wait for it (needs the version: connect first)."""
        if self._version is None:
            raise NatNetLinkError(
                "the NatNet version is unknown: connect() before asking for models"
            )
        with self._cond:
            generation = self._model_generation
        self.send(RequestModelDefinitions())
        deadline = time.monotonic() + (
            self.config.request_timeout_s if timeout_s is None else timeout_s
        )
        with self._cond:
            got = self._wait(
                lambda: self._model_definitions if self._model_generation > generation else None,
                deadline,
            )
        if got is None:
            raise NatNetLinkError("the NatNet server sent no model definitions in time")
        return got

    def echo(self, timeout_s: float | None = None) -> EchoResult:
        """One NAT_ECHOREQUEST round trip."""
        with self._cond:
            self._echo_counter += 1
            stamp = (time.monotonic_ns() << 8) | (self._echo_counter & 0xFF)
        sent = time.monotonic()
        self.send(EchoRequest(stamp & 0xFFFF_FFFF_FFFF_FFFF))
        deadline = sent + (self.config.request_timeout_s if timeout_s is None else timeout_s)
        key = stamp & 0xFFFF_FFFF_FFFF_FFFF
        with self._cond:
            got = self._wait(lambda: self._echoes.pop(key, None), deadline)
        if got is None:
            raise NatNetLinkError("no echo response from the NatNet server in time")
        response, arrived = got
        return EchoResult(arrived - sent, response.received_ticks)

    def send_request(self, command: str, timeout_s: float | None = None) -> Response:
        """Send a text command (NAT_REQUEST) and wait for its NAT_RESPONSE."""
        with self._cond:
            self._responses.clear()
        self.send(Request(command))
        deadline = time.monotonic() + (
            self.config.request_timeout_s if timeout_s is None else timeout_s
        )

        def pop() -> Response | UnrecognizedRequest | None:
            return self._responses.popleft() if self._responses else None

        with self._cond:
            got = self._wait(pop, deadline)
        if isinstance(got, Response):
            return got
        if got is None:
            raise NatNetLinkError(f"no response to {command!r} from the NatNet server in time")
        raise NatNetLinkError(f"the NatNet server did not recognise the request {command!r}")

    # ------------------------------------------------------------------ frames
    def latest_frame(self) -> ReceivedFrame | None:
        """The most recent frame, or None before the first one."""
        with self._cond:
            return self._latest

    def wait_for_frame(
        self, timeout_s: float = 1.0, newer_than: int | None = None
    ) -> ReceivedFrame:
        """The latest frame once there is one (newer than ``newer_than`` frames received)."""
        floor = -1 if newer_than is None else newer_than
        deadline = time.monotonic() + timeout_s
        with self._cond:
            got = self._wait(
                lambda: self._latest if self._frames_received > floor else None, deadline
            )
        if got is None:
            raise NatNetLinkError(f"no NatNet frame arrived within {timeout_s:g} s")
        return got

    def last_tracked(self) -> dict[int, TrackedSighting]:
        """Rigid body id -> the last frame in which it was tracked."""
        with self._cond:
            return dict(self._tracked)

    @property
    def version(self) -> Version | None:
        """The bitstream version in use (from the configuration or the server info)."""
        return self._version

    @property
    def server_info(self) -> ServerInfo | None:
        return self._server_info

    @property
    def model_definitions(self) -> ModelDefinitions | None:
        return self._model_definitions

    @property
    def frames_received(self) -> int:
        return self._frames_received

    @property
    def frames_dropped(self) -> int:
        """Frames that arrived before the version was known (they cannot be decoded)."""
        return self._frames_dropped

    @property
    def decode_errors(self) -> int:
        return self._decode_errors

    @property
    def last_decode_error(self) -> NatNetDecodeError | None:
        return self._last_decode_error

    @property
    def callback_errors(self) -> int:
        return self._callback_errors

    # ------------------------------------------------------------------ internals
    def _wait(self, ready: Callable[[], _T | None], deadline: float) -> _T | None:
        """With the condition held: wait until ``ready()`` gives a value or time runs out."""
        while True:
            value = ready()
            if value is not None:
                return value
            remaining = deadline - time.monotonic()
            if remaining <= 0.0 or self._closed:
                return None
            self._cond.wait(min(remaining, 0.1))

    def _run(self) -> None:
        selector = selectors.DefaultSelector()
        for sock in (self._command, self._data):
            if sock is not None:
                selector.register(sock, selectors.EVENT_READ)
        next_keepalive = time.monotonic() + self.config.keepalive_interval_s
        try:
            while not self._stop.is_set():
                for key, _ in selector.select(self.config.poll_interval_s):
                    self._drain(key.fileobj)  # type: ignore[arg-type]
                if self.config.multicast_group is None and self._server_info is not None:
                    now = time.monotonic()
                    if now >= next_keepalive:
                        next_keepalive = now + self.config.keepalive_interval_s
                        self._send_quietly(KeepAlive())
        finally:
            selector.close()

    def _send_quietly(self, message: Message) -> None:
        with contextlib.suppress(NatNetError):
            self.send(message)

    def _drain(self, sock: socket.socket) -> None:
        for _ in range(256):
            try:
                data, address = sock.recvfrom(_RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return  # ICMP port unreachable from an earlier send, or a closed socket
            self._handle(data, (str(address[0]), int(address[1])), self._clock())

    def _handle(self, data: bytes, source: tuple[str, int], received_at: float) -> None:
        message_id = peek_message_id(data)
        if message_id == MessageId.FRAMEOFDATA:
            self._handle_frame(data, source, received_at)
            return
        version = self._version
        if message_id == MessageId.MODELDEF and version is None:
            return
        try:
            message = decode_packet(data, version or _COMMAND_VERSION)
        except NatNetDecodeError as exc:
            with self._cond:
                self._decode_errors += 1
                self._last_decode_error = exc
            return
        with self._cond:
            if isinstance(message, ServerInfo):
                self._server_info = message
                if self._version is None and is_supported(message.natnet_version):
                    self._version = message.natnet_version
            elif isinstance(message, ModelDefinitions):
                self._model_definitions = message
                self._model_generation += 1
            elif isinstance(message, EchoResponse):
                if len(self._echoes) > 64:
                    self._echoes.clear()
                self._echoes[message.request_timestamp] = (message, time.monotonic())
            elif isinstance(message, (Response, UnrecognizedRequest)):
                self._responses.append(message)
            else:
                return
            self._cond.notify_all()

    def _handle_frame(self, data: bytes, source: tuple[str, int], received_at: float) -> None:
        version = self._version
        if version is None:
            with self._cond:
                self._frames_dropped += 1
            return
        try:
            frame = decode_packet(data, version)
        except NatNetDecodeError as exc:
            with self._cond:
                self._decode_errors += 1
                self._last_decode_error = exc
            return
        if not isinstance(frame, FrameOfData):  # pragma: no cover - peeked id said frame
            return
        received = ReceivedFrame(frame, received_at, source)
        with self._cond:
            self._latest = received
            self._frames_received += 1
            for body in frame.rigid_bodies:
                if body.valid:
                    self._tracked[body.id] = TrackedSighting(body, frame.frame_number, received_at)
            self._cond.notify_all()
        callback = self._on_frame
        if callback is not None:
            try:
                callback(received)
            except Exception as exc:  # a user callback must not kill the receiver
                with self._cond:
                    self._callback_errors += 1
                    self._last_callback_error = exc

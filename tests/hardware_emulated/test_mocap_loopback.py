"""The NatNet emulator and client on loopback, and MocapTracker on top of them.

Every socket has a timeout and every thread is joined: the emulator's ``stop()`` and the
client's ``close()`` run in ``finally`` blocks (context managers).
"""

from __future__ import annotations

import math
import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest

from mantagrid.errors import HardwareConfigError, MocapError, NatNetLinkError
from mantagrid.mocap.natnet.client import NatNetClient, NatNetClientConfig
from mantagrid.mocap.natnet.pose_sources import (
    CircleTrajectory,
    PoseSource,
    PushedPoses,
    yaw_quaternion_y_up,
)
from mantagrid.mocap.natnet.protocol import (
    RequestFrameOfData,
    RigidBodyPose,
    Version,
)
from mantagrid.mocap.natnet.server import NatNetServer, NatNetServerConfig
from mantagrid.mocap.tracker import (
    Y_UP_TO_Z_UP,
    MocapCalibration,
    MocapConfig,
    MocapTracker,
    load_mocap_config,
)

pytestmark = pytest.mark.timeout(60)

LOOPBACK = "127.0.0.1"
GROUP = "239.255.42.99"
VERSIONS = [Version(3, 0), Version(3, 1), Version(4, 0), Version(4, 1)]
V41 = Version(4, 1)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((LOOPBACK, 0))
        port: int = probe.getsockname()[1]
        return port


def multicast_refusal() -> str | None:
    """Why this OS cannot do multicast on loopback (None when it can)."""
    port = free_udp_port()
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    try:
        receiver.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        receiver.bind((GROUP, port))
        membership = socket.inet_aton(GROUP) + socket.inet_aton(LOOPBACK)
        receiver.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, membership)
        receiver.settimeout(1.0)
        sender.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(LOOPBACK))
        sender.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        sender.sendto(b"ping", (GROUP, port))
        receiver.recvfrom(16)
    except OSError as exc:
        return f"the OS refuses multicast on loopback ({GROUP} on {LOOPBACK}): {exc}"
    finally:
        receiver.close()
        sender.close()
    return None


@contextmanager
def emulator(
    source: PoseSource, version: Version = V41, multicast: bool = False, **kw: float
) -> Iterator[NatNetServer]:
    config = NatNetServerConfig(
        host=LOOPBACK,
        command_port=0,
        data_port=free_udp_port() if multicast else 0,
        multicast_group=GROUP if multicast else None,
        version=version,
        **kw,  # type: ignore[arg-type]
    )
    server = NatNetServer(source, config)
    server.start()
    try:
        yield server
    finally:
        server.stop()
    assert not server.running


def client_config(server: NatNetServer, **kw: object) -> NatNetClientConfig:
    return NatNetClientConfig(
        server_address=LOOPBACK,
        local_address=LOOPBACK,
        command_port=server.command_port,
        data_port=server.data_port,
        multicast_group=server.config.multicast_group,
        connect_timeout_s=2.0,
        **kw,  # type: ignore[arg-type]
    )


@contextmanager
def connected(server: NatNetServer, **kw: object) -> Iterator[NatNetClient]:
    client = NatNetClient(client_config(server, **kw))
    try:
        client.connect()
        yield client
    finally:
        client.close()
    assert not client.is_open


def tracker_config(
    server: NatNetServer, objects: dict[str, int | str], **kw: object
) -> MocapConfig:
    return MocapConfig(
        server_address=LOOPBACK,
        local_address=LOOPBACK,
        command_port=server.command_port,
        data_port=server.data_port,
        multicast_group=server.config.multicast_group,
        objects=objects,
        **kw,
    )


def no_natnet_threads_left() -> bool:
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        if not any(t.name.startswith("natnet-") for t in threading.enumerate()):
            return True
        time.sleep(0.01)
    return False


# ---------------------------------------------------------------- handshake and streaming
@pytest.mark.parametrize("version", VERSIONS, ids=str)
def test_handshake_gives_the_version_and_the_model_definitions(version: Version) -> None:
    with emulator(CircleTrajectory(n_bodies=2), version) as server, connected(server) as client:
        info = client.server_info
        assert info is not None and info.natnet_version == version
        assert info.app_name == "Motive"
        assert info.connection is not None and info.connection.data_port == server.data_port
        assert client.version == version
        defs = client.request_model_definitions()
        assert [(d.name, d.id) for d in defs.rigid_bodies] == [("body1", 1), ("body2", 2)]
        assert client.echo().round_trip_s < 0.5
        assert client.send_request("FrameRate").code_as_float == 120.0
        assert client.send_request("Bitstream").text == f"Bitstream,{version}"
        frame = client.wait_for_frame(1.0).frame
        assert [b.id for b in frame.rigid_bodies] == [1, 2]
    assert no_natnet_threads_left()


@pytest.mark.parametrize(
    ("version", "multicast"),
    [(Version(3, 0), False), (Version(4, 1), False), (Version(3, 1), True), (Version(4, 0), True)],
    ids=["unicast-3.0", "unicast-4.1", "multicast-3.1", "multicast-4.0"],
)
def test_the_client_receives_the_frames_of_a_120_hz_stream(
    version: Version, multicast: bool
) -> None:
    if multicast and (reason := multicast_refusal()) is not None:
        pytest.skip(reason)
    trajectory = CircleTrajectory(n_bodies=3)
    with emulator(trajectory, version, multicast) as server, connected(server) as client:
        client.wait_for_frame(1.0)
        received, sent = client.frames_received, server.stats.frames_sent
        client.wait_for_frame(5.0, newer_than=received + 60)  # half a second at 120 Hz
        got = client.frames_received - received
        went = server.stats.frames_sent - sent
        latest = client.latest_frame()
        assert client.decode_errors == 0
    # on loopback nothing is lost: every frame sent arrives (a few may still be in flight)
    assert got >= 60 and got >= went - 5, (got, went)
    assert latest is not None
    expected = trajectory(latest.frame.timestamp_s)
    for got, want in zip(latest.frame.rigid_bodies, expected, strict=True):
        assert got.id == want.id
        assert got.position == pytest.approx(want.position, abs=1e-6)
        assert got.quaternion_xyzw == pytest.approx(want.quaternion_xyzw, abs=1e-6)


def test_a_frame_can_be_requested_on_the_command_port() -> None:
    with emulator(CircleTrajectory(), rate_hz=0.5) as server, connected(server) as client:
        before = client.frames_received
        client.send(RequestFrameOfData())
        assert client.wait_for_frame(1.0, newer_than=before).frame.rigid_bodies


# ---------------------------------------------------------------- the tracker
def test_the_tracker_gives_poses_in_the_platform_frame() -> None:
    yaw = math.radians(30.0)
    source = PushedPoses(
        [
            RigidBodyPose(3, (0.1, 0.2, 0.3), yaw_quaternion_y_up(yaw)),
            RigidBodyPose(4, (1.0, 0.0, -2.0), (0.0, 0.0, 0.0, 1.0)),
        ]
    )
    with emulator(source) as server:
        config = tracker_config(server, {"puck": 3, "cube": "RigidBody4"})
        with MocapTracker(config) as tracker:
            assert tracker.rigid_body_ids == {"puck": 3, "cube": 4}
            poses = tracker.poses()
    puck, cube = poses["puck"], poses["cube"]
    assert puck.valid and cube.valid
    assert puck.position == pytest.approx([0.1, -0.3, 0.2], abs=1e-7)  # x, -z, y
    # A yaw about Motive's +Y is the same yaw about the platform's +Z: (w, 0, 0, sin).
    assert puck.quaternion == pytest.approx(
        [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)], abs=1e-7
    )
    assert cube.position == pytest.approx([1.0, 2.0, 0.0], abs=1e-7)
    assert cube.quaternion == pytest.approx([1.0, 0.0, 0.0, 0.0])
    assert abs(time.monotonic() - puck.timestamp_s) < 1.0


def test_scale_and_translation_apply_after_the_rotation() -> None:
    source = PushedPoses([RigidBodyPose(1, (100.0, 200.0, 300.0), (0.0, 0.0, 0.0, 1.0))])
    calibration = MocapCalibration(scale=0.001, translation_m=(1.0, 2.0, 3.0))
    with emulator(source) as server:
        config = tracker_config(server, {"puck": 1}, calibration=calibration)
        with MocapTracker(config) as tracker:
            pose = tracker.poses()["puck"]
    assert pose.position == pytest.approx([1.0 + 0.1, 2.0 - 0.3, 3.0 + 0.2])


def test_a_body_that_disappears_or_is_untracked_becomes_invalid() -> None:
    a = RigidBodyPose(1, (0.0, 0.5, 0.0), (0.0, 0.0, 0.0, 1.0))
    b = RigidBodyPose(2, (0.25, 0.5, 0.0), (0.0, 0.0, 0.0, 1.0))
    source = PushedPoses([a, b])
    with emulator(source) as server:
        config = tracker_config(server, {"a": 1, "b": 2}, staleness_limit_s=0.05)
        with MocapTracker(config) as tracker:
            client = tracker.client
            seen = tracker.poses()
            assert seen["a"].valid and seen["b"].valid
            last_good_b = seen["b"]
            source.push([a])  # b leaves the stream
            client.wait_for_frame(1.0, newer_than=client.frames_received + 2)
            now = time.monotonic()
            poses = tracker.poses(now)
            assert poses["a"].valid
            assert not poses["b"].valid
            assert poses["b"].position == pytest.approx(last_good_b.position)
            assert poses["b"].timestamp_s < poses["a"].timestamp_s
            assert not tracker.poses(now + 0.1)["b"].valid  # and after the staleness limit
            source.push([a, RigidBodyPose(2, (9.0, 9.0, 9.0), (0.0, 0.0, 0.0, 1.0), False)])
            client.wait_for_frame(1.0, newer_than=client.frames_received + 2)
            flagged = tracker.poses()["b"]
            assert not flagged.valid  # in the frame but flagged untracked: last good pose
            assert flagged.position == pytest.approx(last_good_b.position)


@pytest.mark.timeout(20)  # without hanging
def test_a_stopped_server_makes_poses_stale_without_hanging() -> None:
    with emulator(CircleTrajectory()) as server:
        config = tracker_config(server, {"puck": 1}, staleness_limit_s=0.05)
        tracker = MocapTracker(config)
        try:
            assert tracker.poses()["puck"].valid
            server.stop()
            # frames already on the wire may still come in: wait until the count is still
            count = -1
            while count != tracker.client.frames_received:
                count = tracker.client.frames_received
                time.sleep(0.1)
            pose = tracker.poses(time.monotonic() + 0.1)["puck"]  # twice the limit later
            assert not pose.valid
            with pytest.raises(NatNetLinkError, match="no NatNet frame"):
                tracker.client.wait_for_frame(0.2, newer_than=count)
        finally:
            tracker.close()
    assert no_natnet_threads_left()


@pytest.mark.timeout(20)  # the connect timeout bounds the wait
def test_no_server_raises_mocap_error_quickly() -> None:
    config = MocapConfig(command_port=free_udp_port(), objects={"puck": 1}, connect_timeout_s=0.3)
    no_server = pytest.raises(MocapError, match="no NatNet server answered")
    with no_server as raised, MocapTracker(config):
        pass
    assert isinstance(raised.value.__cause__, NatNetLinkError)  # the library's error, chained
    assert no_natnet_threads_left()


@pytest.mark.timeout(20)  # the first-frame timeout bounds the wait
def test_a_server_that_never_streams_raises_mocap_error() -> None:
    with emulator(CircleTrajectory(), rate_hz=0.1) as server:
        # At 0.1 Hz the server sends one frame at start and the next 10 s later. Wait until
        # that first frame has gone (to nobody) so that the tracker connects to a silent server;
        # on a loaded machine the thread can start late and the frame would reach the tracker.
        deadline = time.monotonic() + 5.0
        while server.stats.frames_sent < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert server.stats.frames_sent == 1
        config = tracker_config(server, {"puck": 1}, first_frame_timeout_s=0.3)
        with pytest.raises(MocapError, match="no NatNet frame arrived"), MocapTracker(config):
            pass


def test_unknown_rigid_body_names_are_a_config_error() -> None:
    with emulator(CircleTrajectory()) as server:
        config = tracker_config(server, {"puck": "nope"})
        with pytest.raises(HardwareConfigError, match="nope"), MocapTracker(config):
            pass


# ---------------------------------------------------------------- calibration rules
def test_the_default_calibration_is_y_up_to_z_up_and_proper() -> None:
    c = np.array(Y_UP_TO_Z_UP)
    assert np.linalg.det(c) == pytest.approx(1.0)
    assert c @ c.T == pytest.approx(np.eye(3))
    cal = MocapCalibration()
    assert cal.position([1.0, 2.0, 3.0]) == pytest.approx([1.0, -3.0, 2.0])
    assert cal.matrix() @ [0.0, 1.0, 0.0] == pytest.approx([0.0, 0.0, 1.0])  # Motive up -> up


@pytest.mark.parametrize(
    ("rotation", "needle"),
    [
        (((1, 0, 0), (0, 0, 1), (0, 1, 0)), "reflection"),  # det -1
        (((1, 0, 0), (0, 2, 0), (0, 0, 1)), "orthonormal"),
    ],
)
def test_improper_calibrations_are_refused(rotation: object, needle: str) -> None:
    with pytest.raises(HardwareConfigError, match=needle):
        load_mocap_config({"objects": {"puck": 1}, "calibration": {"rotation": rotation}})


@pytest.mark.parametrize(
    "data",
    [
        {"objects": {}},
        {"objects": {"a": 1, "b": 1}},
        {"objects": {"a": 1}, "multicast_group": "10.0.0.1"},
        {"objects": {"a": 1}, "server_address": "motive.local"},
        {"objects": {"a": 1}, "natnet_version": "three"},
        {"objects": {"a": 1}, "staleness_limit_s": 0},
        {"objects": {"a": 1}, "bogus": True},
    ],
)
def test_bad_mocap_configs_are_hardware_config_errors(data: dict[str, object]) -> None:
    with pytest.raises(HardwareConfigError):
        load_mocap_config(data)


# ---------------------------------------------------------------- one server per port
def test_a_second_server_on_the_same_ports_refuses_to_start_and_the_first_goes_on() -> None:
    with emulator(CircleTrajectory()) as first:
        second = NatNetServer(
            CircleTrajectory(n_bodies=2),
            NatNetServerConfig(
                host=LOOPBACK, command_port=first.command_port, data_port=first.data_port
            ),
        )
        with pytest.raises(NatNetLinkError) as refused:
            second.start()
        assert f"command port {first.command_port} on {LOOPBACK} is already in use" in str(
            refused.value
        )
        assert not second.running
        second.stop()  # idempotent after a failed start
        requests = first.stats.requests
        with connected(first) as client:
            frame = client.wait_for_frame(1.0).frame
            assert [b.id for b in frame.rigid_bodies] == [1]  # the first server's one body
        assert first.stats.requests > requests  # the handshake reached the first server


def test_a_data_port_held_by_a_local_multicast_listener_still_lets_a_server_start() -> None:
    # Clients on one host share the data port (address reuse, as NatNet clients do):
    # the emulator's data socket may share it too; only the command socket is exclusive.
    data_port = free_udp_port()
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    try:
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if hasattr(socket, "SO_REUSEPORT"):
            listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        listener.bind(("", data_port))
        config = NatNetServerConfig(host=LOOPBACK, command_port=0, data_port=data_port)
        with NatNetServer(CircleTrajectory(), config) as server:
            assert server.data_port == data_port
            with connected(server) as client:
                client.wait_for_frame(1.0)
    finally:
        listener.close()


def test_a_command_port_in_use_by_anything_is_refused() -> None:
    holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    try:
        holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        holder.bind((LOOPBACK, 0))
        port = holder.getsockname()[1]
        server = NatNetServer(
            CircleTrajectory(), NatNetServerConfig(host=LOOPBACK, command_port=port, data_port=0)
        )
        with pytest.raises(NatNetLinkError, match=f"command port {port} on 127.0.0.1 is already"):
            server.start()
    finally:
        holder.close()

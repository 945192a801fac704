"""``mantagrid mocap``: the NatNet server emulator and a NatNet packet decoder.

- ``mantagrid mocap serve`` runs the emulator standalone (command port = port base, data
  port = port base + 1) until Ctrl-C or ``--duration-s``;
- ``mantagrid mocap decode FILE...`` prints every frame of data in raw NatNet payload
  files (``.bin``) or pcap / pcapng captures as one JSON line each, in the mocap's frame
  (:mod:`mantagrid.commands.mocap_decode`, which says what happens to damaged files).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer

from mantagrid.commands.mocap_decode import PortBaseOption, VersionOption, decode, frame_json
from mantagrid.errors import ConfigError

if TYPE_CHECKING:
    from mantagrid.mocap.natnet.server import NatNetServer

EMULATED_VERSION_CHOICES = ("3.0", "3.1", "4.0", "4.1")


def serve(
    port_base: PortBaseOption = 1510,
    multicast: Annotated[
        str | None,
        typer.Option("--multicast", help="stream to this group (e.g. 239.255.42.99), not unicast"),
    ] = None,
    natnet_version: VersionOption = "4.1",
    scripted: Annotated[
        bool, typer.Option("--scripted", help="rigid bodies going round a circle (else static)")
    ] = False,
    bodies: Annotated[int, typer.Option("--bodies", help="how many rigid bodies", min=1)] = 1,
    rate_hz: Annotated[float, typer.Option("--rate-hz", help="frames per second")] = 120.0,
    duration_s: Annotated[
        float | None, typer.Option("--duration-s", help="stop after this long (default: Ctrl-C)")
    ] = None,
    host: Annotated[
        str, typer.Option("--host", help="address to bind (0.0.0.0: every interface)")
    ] = "127.0.0.1",
    interface: Annotated[
        str, typer.Option("--interface", help="interface multicast is sent on")
    ] = "127.0.0.1",
) -> None:
    """Run the NatNet server emulator (answers like Motive, streams NAT_FRAMEOFDATA)."""
    from mantagrid.mocap.natnet.pose_sources import CircleTrajectory, PoseSource, StaticPoses
    from mantagrid.mocap.natnet.protocol import RigidBodyPose, Version
    from mantagrid.mocap.natnet.server import NatNetServer, NatNetServerConfig

    text = natnet_version or "4.1"
    if text not in EMULATED_VERSION_CHOICES:
        raise ConfigError(
            f"bad --natnet-version {text!r}: the emulator speaks "
            + ", ".join(EMULATED_VERSION_CHOICES)
        )
    if duration_s is not None and not duration_s > 0.0:
        raise ConfigError(f"--duration-s must be positive, got {duration_s:g}")
    version = Version.parse(text)
    source: PoseSource
    if scripted:
        trajectory = CircleTrajectory(n_bodies=bodies)
        source = trajectory
        motion = (
            f"going round a circle of radius {trajectory.radius_m:g} m every "
            f"{trajectory.period_s:g} s at height y = {trajectory.height_m:g} m "
            "(Motive frame, Y up)"
        )
    else:
        source = StaticPoses(
            tuple(
                RigidBodyPose(k + 1, (0.3 * k, 0.75, 0.0), (0.0, 0.0, 0.0, 1.0))
                for k in range(bodies)
            )
        )
        motion = "standing still (use --scripted for motion)"
    config = NatNetServerConfig(
        host=host,
        command_port=port_base,
        data_port=port_base + 1,
        multicast_group=multicast,
        multicast_interface=interface,
        version=version,
        rate_hz=rate_hz,
    )
    server = NatNetServer(source, config)
    server.start()
    try:
        _announce(server, multicast, interface, host, rate_hz, motion, duration_s)
        server.serve_forever(duration_s)
    finally:
        server.stop()
    stats = server.stats
    typer.echo(
        f"stopped: {stats.frames_sent} frames, {stats.packets_sent} packets sent, "
        f"{stats.requests} requests answered, {len(stats.clients)} client(s)"
    )


def _announce(
    server: NatNetServer,
    multicast: str | None,
    interface: str,
    host: str,
    rate_hz: float,
    motion: str,
    duration_s: float | None,
) -> None:
    config = server.config
    names = ", ".join(f"{d.name} (id {d.id})" for d in server.model_definitions.rigid_bodies)
    transport = (
        f"multicast to {multicast}:{server.data_port} on {interface}"
        if multicast
        else f"unicast from port {server.data_port} to each client that connects"
    )
    typer.echo(
        f"NatNet {config.version} server emulator ({config.app_name} {config.app_version}): "
        f"command {host}:{server.command_port}, data {transport}"
    )
    typer.echo(f"streaming {names} at {rate_hz:g} Hz, {motion}")
    typer.echo("press Ctrl-C to stop" if duration_s is None else f"for {duration_s:g} s")


def register(app: typer.Typer) -> None:
    """Add the ``mocap`` command group to the top-level app."""
    group = typer.Typer(
        name="mocap",
        help="OptiTrack NatNet: a Motive emulator and a packet decoder.",
        no_args_is_help=True,
    )
    group.command("serve")(serve)
    group.command("decode")(decode)
    app.add_typer(group, name="mocap")


__all__ = ["decode", "frame_json", "register", "serve"]

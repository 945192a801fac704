"""``mantagrid view`` (an interactive run in the browser) and the ``--view`` of ``demo``,
``reach`` and ``run`` (:func:`live_viewer`). Needs the ``view`` extra (viser)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any

import typer

from mantagrid.commands.common import FabricOption, GridOption, SeedOption, backend_options

if TYPE_CHECKING:
    import viser

    from mantagrid.objects import ObjectSpec
    from mantagrid.platform.base import Platform
    from mantagrid.viewer.live import LiveViewer

ViewOption = Annotated[
    bool, typer.Option("--view", help="watch it in the browser (needs mantagrid[view])")
]
HostOption = Annotated[
    str, typer.Option("--host", help="address the viewer listens on (127.0.0.1: this machine)")
]
PortOption = Annotated[int, typer.Option("--port", help="the viewer's port (0: any free one)")]
SpeedOption = Annotated[
    str, typer.Option("--speed", help="0.25, 0.5, 1, 2, 4 times real time, or max")
]


def parse_speed(text: str) -> float | None:
    """``--speed``: a factor over real time (0.25 to 4), or ``max`` (as fast as possible)."""
    import math

    from mantagrid.errors import ConfigError

    if text.strip().lower() in ("max", "fast", "as-fast-as-possible"):
        return None
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"--speed: {text!r} is not a number or 'max'") from None
    if not (math.isfinite(value) and 0.25 <= value <= 4.0):
        raise ConfigError(f"--speed: {text!r} out of range (0.25 to 4, or max)")
    return value


def check_port(port: int) -> None:
    """``--port``: 0 (any free one) to 65535."""
    from mantagrid.errors import ConfigError

    if not 0 <= port <= 65535:
        raise ConfigError(f"--port: {port} is not a port number (0 to 65535)")


@dataclass(frozen=True)
class ViewArgs:
    """``--view`` and its options, checked before any work."""

    host: str = "127.0.0.1"
    port: int = 8080
    speed: float | None = 1.0

    @classmethod
    def from_options(cls, view: bool, host: str, port: int, speed: str) -> ViewArgs | None:
        """The parsed options; ``None`` without ``--view``. A bad ``--speed`` or a missing
        ``view`` extra fails here, before a backend is built."""
        pace = parse_speed(speed)
        check_port(port)
        if not view:
            return None
        from mantagrid.viewer.server import require_viser

        require_viser()
        return cls(host, port, pace)


def enter_viewer(
    stack: contextlib.ExitStack,
    args: ViewArgs | None,
    platform: Platform,
    objects: Sequence[ObjectSpec],
    *,
    targets: Mapping[str, tuple[float, float]],
    routes: Mapping[str, tuple[int, ...]] | None = None,
) -> list[Any]:
    """The recorders ``--view`` adds to a job (none without it); the viewer closes with
    ``stack``."""
    if args is None:
        return []
    viewer = live_viewer(
        platform,
        objects,
        host=args.host,
        port=args.port,
        targets=targets,
        routes=routes,
        speed=args.speed,
    )
    return [stack.enter_context(viewer)]


@contextlib.contextmanager
def viewer_server(host: str, port: int) -> Iterator[viser.ViserServer]:
    """A viser server on ``host``:``port`` (its address on stderr), stopped after."""
    from mantagrid.viewer.server import require_viser

    require_viser()
    from mantagrid.viewer.server import start_server, url_of

    with contextlib.redirect_stdout(sys.stderr):  # viser's banner: keep stdout for --json
        server = start_server(host, port)
    try:
        typer.echo(f"viewer: {url_of(server)}", err=True)
        yield server
    finally:
        with contextlib.redirect_stdout(sys.stderr):
            server.stop()


@contextlib.contextmanager
def live_viewer(
    platform: Platform,
    objects: Sequence[ObjectSpec],
    *,
    host: str,
    port: int,
    targets: Mapping[str, tuple[float, float]] | None = None,
    routes: Mapping[str, tuple[int, ...]] | None = None,
    speed: float | None = 1.0,
    interactive: bool = False,
) -> Iterator[LiveViewer]:
    """A live viewer of ``platform`` on a new server, closed after."""
    from mantagrid.viewer.live import LiveViewer

    with viewer_server(host, port) as server:
        viewer = LiveViewer(
            server,
            platform,
            objects,
            targets=targets,
            routes=routes,
            speed=speed,
            interactive=interactive,
        )
        try:
            yield viewer
        finally:
            viewer.close()


@contextlib.contextmanager
def watch_trials(args: ViewArgs | None) -> Iterator[None]:
    """Inside the block, every episode is shown in the browser (``--view`` of an experiment's
    ``--trial``); nothing without ``--view``."""
    if args is None:
        yield
        return
    from mantagrid.runtime.watch import watching
    from mantagrid.viewer.trial_watch import TrialViewer

    with viewer_server(args.host, args.port) as server:
        factory = TrialViewer(server, speed=args.speed)
        try:
            with watching(factory):
                yield
        finally:
            factory.close()


def register(app: typer.Typer) -> None:
    @app.command()
    def view(
        grid: GridOption = "2x2",
        backend: Annotated[
            str, typer.Option("--backend", help="fabric (default), surface, mock")
        ] = "fabric",
        objects: Annotated[
            list[str] | None,
            typer.Option("--object", help="catalogue name or spec; repeat for more (M0, M1, ...)"),
        ] = None,
        host: HostOption = "127.0.0.1",
        port: PortOption = 8080,
        seconds: Annotated[
            float | None,
            typer.Option("--seconds", help="stop after this much simulated time (scripts)"),
        ] = None,
        speed: SpeedOption = "1",
        compensation: Annotated[
            str, typer.Option("--compensation", help="strategy protecting resting objects")
        ] = "level",
        fabric: FabricOption = None,
        seed: SeedOption = 0,
    ) -> None:
        """Watch and drive a platform in the browser: the demo scene (a sphere sent from
        M0 to the demo's target in M3) by default; click the sheet to send an object."""
        from mantagrid.commands.reach import demo_target
        from mantagrid.control.compensation import get_strategy
        from mantagrid.errors import ConfigError
        from mantagrid.layout import Layout
        from mantagrid.objects import resolve_object
        from mantagrid.platform.base import PlacedObject, Scene
        from mantagrid.platform.registry import create_platform
        from mantagrid.runtime.tuning import platform_reach_config
        from mantagrid.viewer.server import require_viser
        from mantagrid.viewer.session import ViewSession

        require_viser()
        layout = Layout.from_grid(grid)
        specs = [resolve_object(o) for o in (objects or ["sphere"])]
        if len(specs) > layout.n_modules:
            raise ConfigError(f"{len(specs)} objects for {layout.n_modules} module(s)")
        placed = [PlacedObject(s, *layout.module_center(i)) for i, s in enumerate(specs)]
        Scene(tuple(placed)).validate_for(layout)
        if seconds is not None and not seconds > 0:
            raise ConfigError(f"--seconds: {seconds} must be positive")
        pace = parse_speed(speed)
        check_port(port)
        get_strategy(compensation)
        target = demo_target(layout) if layout.rows >= 2 and layout.cols >= 2 else None
        with (
            create_platform(backend, layout, backend_options(None, fabric)) as platform,
            live_viewer(
                platform, specs, host=host, port=port, speed=pace, interactive=True
            ) as viewer,
        ):
            config = platform_reach_config(platform)
            session = ViewSession(platform, viewer, config, compensation=compensation, seed=seed)
            session.start(placed)
            if target is not None:
                session.send(specs[0].name, target)
            last = session.run(seconds)
            typer.echo(
                f"viewed {session.elapsed_s + last.time_s:.1f} s simulated "
                f"({viewer.steps} periods); {viewer.pacer.describe()}"
            )

"""``mantagrid reach`` (one object to one target) and ``mantagrid demo`` (the main job)."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from mantagrid.commands.common import (
    DeadActuatorsOption,
    FabricOption,
    GridOption,
    JsonOption,
    RunsOption,
    SeedOption,
    backend_options,
    parse_point,
    print_json,
)
from mantagrid.commands.view import (
    HostOption,
    PortOption,
    SpeedOption,
    ViewArgs,
    ViewOption,
    enter_viewer,
)

if TYPE_CHECKING:
    from mantagrid.layout import Layout
    from mantagrid.runtime.reach_config import ReachResult

ObjectOption = Annotated[str, typer.Option("--object", help="catalogue name or object spec")]
ModeOption = Annotated[
    str, typer.Option("--mode", help="passing mode: timed (the paper's) or closed-loop (ours)")
]
DirectionOption = Annotated[
    str, typer.Option("--direction", help="where objects cross a boundary: center, left, right")
]
TimeoutOption = Annotated[float, typer.Option("--timeout-s", help="give up after this (sim) time")]
VideoOption = Annotated[bool, typer.Option("--video", help="also record an MP4 (offscreen)")]
FiguresOption = Annotated[
    bool,
    typer.Option(
        "--figures/--no-figures",
        help="draw trajectory.png and actuators.png into the run folder (about 2-3 s)",
    ),
]
BackendOption = Annotated[
    str, typer.Option("--backend", help="fabric (the MuJoCo fabric), surface, mock, hardware")
]
ConfigOption = Annotated[
    Path | None,
    typer.Option(
        "--config",
        help="backend config file: the hardware YAML, surface parameters, or a fabric config",
    ),
]


def _run(
    *,
    grid: str,
    obj: str,
    start: str | None,
    target: str | None,
    mode: str,
    direction: str,
    seed: int,
    timeout_s: float,
    threshold_m: float,
    runs_dir: Path,
    video: bool,
    as_json: bool,
    backend: str,
    figures: bool = True,
    config: Path | None,
    fabric: str | None,
    name: str,
    default_target: bool,
    view: ViewArgs | None = None,
    dead_actuators: str | None = None,
) -> None:
    from mantagrid.layout import Layout
    from mantagrid.objects import resolve_object
    from mantagrid.platform.base import PlacedObject, Scene
    from mantagrid.platform.registry import create_platform
    from mantagrid.runtime.reach import ReachTask
    from mantagrid.runtime.reach_job import ReachJobOptions, run_reach_job
    from mantagrid.runtime.tuning import platform_reach_config, tuned_reach_config

    layout = Layout.from_grid(grid)
    spec = resolve_object(obj)
    start_xy, target_xy = _task_points(layout, start, target, default_target)
    Scene((PlacedObject(spec, *start_xy),)).validate_for(layout)  # before the run folder
    requested: dict[str, Any] = {
        "mode": mode,
        "direction": direction,
        "timeout_s": timeout_s,
        "success": {"threshold_m": threshold_m},
    }
    tuned_reach_config(None, **requested)  # bad input fails before a backend is built
    platform = create_platform(backend, layout, backend_options(config, fabric, dead_actuators))
    with platform, contextlib.ExitStack() as stack:
        routes: dict[str, tuple[int, ...]] = {}
        if view is not None:
            from mantagrid.planning.routes import ManhattanRouter

            route = ManhattanRouter().route(
                layout, layout.module_of(*start_xy), layout.module_of(*target_xy)
            )
            routes[spec.name] = tuple(route)
        recorders = enter_viewer(
            stack, view, platform, [spec], targets={spec.name: target_xy}, routes=routes
        )
        reach_config = platform_reach_config(platform, **requested)
        options = ReachJobOptions(
            task=ReachTask(spec, start_xy, target_xy),
            config=reach_config,
            seed=seed,
            runs_dir=runs_dir,
            name=f"{name}-{spec.name}",
            video=video,
            show_progress=not as_json,
            figures=figures,
            recorders=recorders,
        )
        render = getattr(platform, "render", None) if video else None
        result, run_dir = run_reach_job(platform, options, render=render)
    if as_json:
        print_json(_report(result, run_dir))
    else:
        _echo_result(result, run_dir)
    if not result.success:
        raise typer.Exit(1)


def _task_points(
    layout: Layout, start: str | None, target: str | None, default_target: bool
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The start (default: M0's centre) and the target (default: the demo's, when allowed),
    parsed and checked to lie on the grid; the error names the option."""
    from mantagrid.errors import ConfigError, PointOutsideError

    start_xy = parse_point(start) if start is not None else layout.module_center(0)
    if target is not None:
        target_xy = parse_point(target)
    elif default_target:
        target_xy = demo_target(layout)
    else:
        raise ConfigError("give a target with --target X,Y")
    for what, (x, y) in (("start", start_xy), ("target", target_xy)):
        try:
            layout.module_of(x, y)
        except PointOutsideError as err:
            raise PointOutsideError(f"--{what}: {err}") from None
    return start_xy, target_xy


def _report(result: ReachResult, run_dir: Path) -> dict[str, Any]:
    """The ``--json`` report of a reach."""
    return {
        "success": result.success,
        "final_error_m": result.final_error_m,
        "time_s": result.time_s,
        "modules_visited": result.modules_visited,
        "transfers": result.transfers,
        "retries": result.retries,
        "outcome": result.outcome,
        "reason": result.reason,
        "run_dir": str(run_dir),
    }


def _echo_result(result: ReachResult, run_dir: Path) -> None:
    """The text report of a reach: the route taken, the outcome, the run folder."""
    error = "n/a" if result.final_error_m is None else f"{result.final_error_m:.4f} m"
    typer.echo("modules visited: " + " -> ".join(f"M{m}" for m in result.modules_visited))
    typer.echo(
        f"{'reached' if result.success else 'FAILED (' + result.outcome + ')'}: "
        f"final error {error} after {result.time_s:.1f} s simulated, "
        f"{result.transfers} transfer(s), {result.retries} retry(ies)"
    )
    if result.reason:
        typer.echo(f"why: {result.reason}")
    typer.echo(f"run folder: {run_dir}")


def demo_target(layout: object) -> tuple[float, float]:
    """The demo's target: off-centre in the module right of and below M0 (M3 on 2x2)."""
    from mantagrid.errors import ConfigError
    from mantagrid.layout import Layout

    assert isinstance(layout, Layout)
    if layout.rows < 2 or layout.cols < 2:
        raise ConfigError(
            f"the demo needs at least a 2x2 grid (it crosses two boundaries), got {layout.grid}"
        )
    cx, cy = layout.module_center(1 + layout.cols)
    return (cx + 0.05 * layout.pitch_m / 0.5, cy - 0.05 * layout.pitch_m / 0.5)


def register(app: typer.Typer) -> None:
    _register_reach(app)
    _register_demo(app)


def _register_reach(app: typer.Typer) -> None:
    @app.command()
    def reach(
        grid: GridOption = "2x2",
        obj: ObjectOption = "sphere",
        start: Annotated[
            str | None, typer.Option("--start", help="X,Y in metres (default: M0's centre)")
        ] = None,
        target: Annotated[str | None, typer.Option("--target", help="X,Y in metres")] = None,
        mode: ModeOption = "closed-loop",
        direction: DirectionOption = "center",
        seed: SeedOption = 0,
        timeout_s: TimeoutOption = 90.0,
        threshold_m: Annotated[
            float, typer.Option("--threshold", help="success radius in metres")
        ] = 0.03,
        runs_dir: RunsOption = Path("runs"),
        video: VideoOption = False,
        figures: FiguresOption = True,
        as_json: JsonOption = False,
        backend: BackendOption = "fabric",
        config: ConfigOption = None,
        fabric: FabricOption = None,
        dead_actuators: DeadActuatorsOption = None,
        view: ViewOption = False,
        host: HostOption = "127.0.0.1",
        port: PortOption = 8080,
        speed: SpeedOption = "1",
    ) -> None:
        """Move one object to a target point: route, pass hop by hop, position control."""
        _run(
            grid=grid,
            obj=obj,
            start=start,
            target=target,
            mode=mode,
            direction=direction,
            seed=seed,
            timeout_s=timeout_s,
            threshold_m=threshold_m,
            runs_dir=runs_dir,
            video=video,
            figures=figures,
            as_json=as_json,
            backend=backend,
            config=config,
            fabric=fabric,
            dead_actuators=dead_actuators,
            name="reach",
            default_target=False,
            view=ViewArgs.from_options(view, host, port, speed),
        )


def _register_demo(app: typer.Typer) -> None:
    @app.command()
    def demo(
        grid: GridOption = "2x2",
        obj: ObjectOption = "sphere",
        mode: ModeOption = "closed-loop",
        seed: SeedOption = 0,
        runs_dir: RunsOption = Path("runs"),
        video: VideoOption = False,
        as_json: JsonOption = False,
        fabric: FabricOption = None,
        dead_actuators: DeadActuatorsOption = None,
        view: ViewOption = False,
        host: HostOption = "127.0.0.1",
        port: PortOption = 8080,
        speed: SpeedOption = "1",
    ) -> None:
        """The main job: a simulated reach task from M0's centre to a point in M3 (2x2).

        The object crosses two module boundaries and is positioned within 3 cm; everything
        is written to a run folder.
        """
        _run(
            grid=grid,
            obj=obj,
            start=None,
            target=None,
            mode=mode,
            direction="center",
            seed=seed,
            timeout_s=90.0,
            threshold_m=0.03,
            runs_dir=runs_dir,
            video=video,
            as_json=as_json,
            backend="fabric",
            config=None,
            fabric=fabric,
            dead_actuators=dead_actuators,
            name="demo",
            default_target=True,
            view=ViewArgs.from_options(view, host, port, speed),
        )

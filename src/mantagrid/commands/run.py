"""``mantagrid run``: several objects to their targets at once, on one platform."""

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
    from mantagrid.runtime.parallel import MultiResult


def register(app: typer.Typer) -> None:
    @app.command()
    def run(
        tasks: Annotated[
            Path, typer.Option("--tasks", help="JSON list of {object, start, target}")
        ],
        grid: GridOption = "2x2",
        policy: Annotated[
            str, typer.Option("--policy", help="same-module, edge-adjacent or diagonal")
        ] = "same-module",
        mode: Annotated[str, typer.Option("--mode", help="timed or closed-loop")] = "closed-loop",
        seed: SeedOption = 0,
        timeout_s: Annotated[float, typer.Option("--timeout-s")] = 120.0,
        runs_dir: RunsOption = Path("runs"),
        backend: Annotated[
            str,
            typer.Option("--backend", help="fabric (the MuJoCo fabric), surface, mock, hardware"),
        ] = "fabric",
        config: Annotated[Path | None, typer.Option("--config")] = None,
        fabric: FabricOption = None,
        dead_actuators: DeadActuatorsOption = None,
        as_json: JsonOption = False,
        view: ViewOption = False,
        host: HostOption = "127.0.0.1",
        port: PortOption = 8080,
        speed: SpeedOption = "1",
    ) -> None:
        """Plan conflict-free module paths and run every object's controllers in parallel."""
        from mantagrid.layout import Layout
        from mantagrid.planning import SeparationPolicy
        from mantagrid.platform.base import PlacedObject, Scene
        from mantagrid.platform.registry import create_platform
        from mantagrid.runtime.multi_job import MultiJobOptions, run_multi_job
        from mantagrid.runtime.task_file import load_tasks
        from mantagrid.runtime.tuning import platform_reach_config, tuned_reach_config

        layout = Layout.from_grid(grid)
        object_tasks = load_tasks(tasks, layout)
        # the scene's checks (overlapping starts) before a platform or a run folder
        Scene(tuple(PlacedObject(t.obj, *t.start) for t in object_tasks)).validate_for(layout)
        SeparationPolicy.parse(policy)  # a bad policy fails before the platform is built
        tuned_reach_config(None, mode=mode, timeout_s=timeout_s)  # fails before a backend
        viewing = ViewArgs.from_options(view, host, port, speed)
        with (
            create_platform(
                backend, layout, backend_options(config, fabric, dead_actuators)
            ) as platform,
            contextlib.ExitStack() as stack,
        ):
            targets = {t.name: t.target for t in object_tasks if not t.parked}
            specs = [t.obj for t in object_tasks]
            recorders = enter_viewer(stack, viewing, platform, specs, targets=targets)
            options = MultiJobOptions(
                tasks=object_tasks,
                config=platform_reach_config(platform, mode=mode, timeout_s=timeout_s),
                policy=policy,
                seed=seed,
                runs_dir=runs_dir,
                name=f"run-{len(object_tasks)}-objects",
                show_progress=not as_json,
                recorders=recorders,
            )
            result, run_dir = run_multi_job(platform, options)
        _print_report(_report_rows(result, run_dir), result, run_dir, as_json)
        if not result.success:
            raise typer.Exit(1)


def _report_rows(result: MultiResult, run_dir: Path) -> list[dict[str, Any]]:
    """One row per object, moving or parked, for ``--json`` and the text report."""
    return [
        {
            "object": r.object_name,
            "success": r.success,
            "final_error_m": r.final_error_m,
            "final_position": None if r.final_position is None else list(r.final_position),
            "time_s": r.time_s,
            "modules_visited": r.modules_visited,
            "transfers": r.transfers,
            "retries": r.retries,
            "outcome": r.outcome,
            "run_dir": str(run_dir),
        }
        for r in (*result.results.values(), *result.parked.values())
    ]


def _print_report(
    report: list[dict[str, Any]], result: MultiResult, run_dir: Path, as_json: bool
) -> None:
    if as_json:
        print_json(report)
        return
    for row in report:
        typer.echo(_report_line(row))
    typer.echo(f"makespan {result.makespan} steps, {result.arbitrations} arbitrations")
    typer.echo(f"run folder: {run_dir}")


def _report_line(row: dict[str, Any]) -> str:
    """One object's line of the text report: a moving object's error and route, a parked
    object's final position (``final_error_m`` is then how far it was pushed)."""
    route = " -> ".join(f"M{m}" for m in row["modules_visited"])
    if row["outcome"] == "parked":
        where = row["final_position"]
        at = "untracked" if where is None else f"at ({where[0]:+.3f}, {where[1]:+.3f})"
        moved = "" if row["final_error_m"] is None else f", moved {row['final_error_m']:.3f} m"
        stayed = "stayed" if row["success"] else "LEFT its module"
        return f"{row['object']:<12} {'parked':<18} {stayed} {at}{moved}  {route}"
    error = "n/a" if row["final_error_m"] is None else f"{row['final_error_m']:.3f} m"
    return f"{row['object']:<12} {row['outcome']:<18} error {error}  {route}"

"""The ``mantagrid demo`` job: a passing run on a given platform, written to a run folder.

The caller builds the platform (the simulation for the CLI) and passes it in; this module
adds the run folder, progress display, the optional video, and the figures.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mantagrid.control.passing import PassingSchedule
from mantagrid.layout import Layout
from mantagrid.logs import RunWriter, actuator_array, object_track, read_trajectory
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import Observation, Platform
from mantagrid.plotting import plot_actuators, plot_top_view
from mantagrid.runtime.passing_demo import (
    PassingRunResult,
    check_route,
    default_route,
    run_passing,
    steps_for,
)


@dataclass(frozen=True)
class DemoOptions:
    layout: Layout
    obj: ObjectSpec
    schedule: PassingSchedule
    route: Sequence[int] | None = None
    seed: int = 0
    runs_dir: Path = Path("runs")
    video: bool = False
    show_progress: bool = True

    def resolved_route(self) -> tuple[int, ...]:
        if self.route is None:
            return default_route(self.layout)
        return check_route(self.layout, self.route)


def run_demo_job(
    platform: Platform,
    options: DemoOptions,
    render: Callable[[], Any] | None = None,
) -> tuple[PassingRunResult, Path]:
    """Run the demo on ``platform``; ``render`` returns an RGB frame when a video is wanted."""
    route = options.resolved_route()
    config = {
        "job": "demo",
        "object": options.obj.to_dict(),
        "route": list(route),
        "schedule": {
            "h_raise_m": options.schedule.h_raise_m,
            "t_raise_s": options.schedule.t_raise_s,
            "t_settle_s": options.schedule.t_settle_s,
        },
        "seed": options.seed,
        "platform": platform.describe(),
    }
    total = steps_for(route, options.schedule, platform.control_period_s)
    with RunWriter(
        root=options.runs_dir, name=f"demo-{options.obj.name}", config=config, seed=options.seed
    ) as writer:
        video_cm = None
        if options.video:
            if render is None:
                from mantagrid.errors import ConfigError

                raise ConfigError("this platform cannot render: --video needs the simulation")
            from mantagrid.video import VideoWriter

            fps = max(1, int(round(1.0 / platform.control_period_s)))
            video_cm = VideoWriter(writer.path_for("video.mp4"), fps=fps)
        progress, advance = _progress(options.show_progress, total)

        def on_step(observation: Observation, phase: str) -> None:
            if video_cm is not None and render is not None:
                video_cm.append(render())
            advance(phase, observation.time_s)

        try:
            with progress:
                result = run_passing(
                    platform,
                    options.obj,
                    route,
                    options.schedule,
                    seed=options.seed,
                    writer=writer,
                    on_step=on_step,
                )
        finally:
            if video_cm is not None:
                video_cm.close()
        writer.flush()
        writer.write_summary(result.to_dict())
        _figures(writer.path, options.layout, result)
    return result, writer.path


def _figures(run_dir: Path, layout: Layout, result: PassingRunResult) -> None:
    table = read_trajectory(run_dir)
    name = result.object_name
    track = object_track(table, name)
    target = layout.module_center(result.route[-1])
    plot_top_view(
        layout,
        {name: track},
        run_dir / "trajectory.png",
        targets={name: target},
        title=f"{name}: "
        + " -> ".join(f"M{m}" for m in result.route)
        + (" (reached)" if result.success else " (FAILED)"),
    )
    times = table.column("time_s").to_numpy()
    plot_actuators(
        times,
        actuator_array(table, "meas"),
        run_dir / "actuators.png",
        labels=[f"A{i}" for i in range(layout.n_actuators)],
        title="measured actuator heights",
    )


class _NullProgress:
    def __enter__(self) -> _NullProgress:
        return self

    def __exit__(self, *args: object) -> None:
        return None


def _progress(show: bool, total: int) -> tuple[Any, Callable[[str, float], None]]:
    if not show:
        return _NullProgress(), lambda phase, time_s: None
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    progress = Progress(
        TextColumn("[bold]{task.description:<22}"),
        BarColumn(),
        TextColumn("sim {task.fields[sim_time]:5.1f} s"),
        TimeElapsedColumn(),
    )
    task = progress.add_task("starting", total=total, sim_time=0.0)

    def advance(phase: str, time_s: float) -> None:
        progress.update(task, advance=1, description=phase, sim_time=time_s)

    return progress, advance

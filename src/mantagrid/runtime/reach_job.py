"""A reach task as a job: run folder, progress display, optional video, figures.

The caller builds the platform (the simulation for the CLI) and passes it in.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mantagrid.logs import RunWriter, actuator_array, object_track, read_trajectory
from mantagrid.platform.base import Observation, Platform
from mantagrid.plotting import plot_actuators, plot_top_view
from mantagrid.progress import NullProgress
from mantagrid.runtime.reach import (
    ActuatorRequest,
    ReachConfig,
    ReachResult,
    ReachTask,
    TaskEvent,
    run_reach,
)


@dataclass(frozen=True)
class ReachJobOptions:
    task: ReachTask
    config: ReachConfig
    seed: int = 0
    runs_dir: Path = Path("runs")
    name: str | None = None
    video: bool = False
    show_progress: bool = True
    figures: bool = True


def run_reach_job(
    platform: Platform,
    options: ReachJobOptions,
    render: Callable[[], Any] | None = None,
) -> tuple[ReachResult, Path]:
    """Run one reach task on ``platform`` into a new run folder; return result and folder."""
    task = options.task
    config = {
        "job": "reach",
        "object": task.obj.to_dict(),
        "start": list(task.start),
        "target": list(task.target),
        "reach": options.config.to_dict(),
        "seed": options.seed,
        "platform": platform.describe(),
    }
    name = options.name or f"reach-{task.obj.name}"
    with RunWriter(root=options.runs_dir, name=name, config=config, seed=options.seed) as writer:
        video_cm = None
        if options.video:
            if render is None:
                from mantagrid.errors import ConfigError

                raise ConfigError("this platform cannot render: --video needs the simulation")
            from mantagrid.video import VideoWriter

            fps = max(1, int(round(1.0 / platform.control_period_s)))
            video_cm = VideoWriter(writer.path_for("video.mp4"), fps=fps)
        progress, advance = _progress(options.show_progress, options.config.timeout_s)
        phase = ["starting"]

        def on_step(obs: Observation, request: ActuatorRequest, events: list[TaskEvent]) -> None:
            writer.log_step(obs, obs.applied_commands)
            for platform_event in obs.events:
                writer.log_event(
                    platform_event.kind,
                    platform_event.message,
                    time_s=platform_event.time_s,
                    **platform_event.data,
                )
            for event in events:
                writer.log_event(event.kind, event.message, time_s=event.time_s, **event.data)
                if event.kind in ("phase", "pass_start", "retry", "handover"):
                    phase[0] = event.message
            if video_cm is not None and render is not None:
                video_cm.append(render())
            advance(f"{request.role}: {phase[0]}"[:40], obs.time_s)

        try:
            with progress:
                result = run_reach(
                    platform, task, options.config, seed=options.seed, on_step=on_step
                )
        finally:
            if video_cm is not None:
                video_cm.close()
        writer.flush()
        writer.write_summary({**result.to_dict(), "run_dir": str(writer.path)})
        if options.figures:
            reach_figures(writer.path, platform, result, options.config.threshold_m)
    return result, writer.path


def reach_figures(
    run_dir: Path, platform: Platform, result: ReachResult, threshold_m: float
) -> None:
    """``trajectory.png`` (start, target, threshold circle) and ``actuators.png``."""
    layout = platform.layout
    table = read_trajectory(run_dir)
    name = result.object_name
    track = object_track(table, name)
    verdict = "reached" if result.success else result.outcome.replace("_", " ")
    error = "" if result.final_error_m is None else f", error {100 * result.final_error_m:.1f} cm"
    plot_top_view(
        layout,
        {name: track[:, :2]},
        run_dir / "trajectory.png",
        starts={name: result.start},
        targets={name: result.target},
        threshold_m=threshold_m,
        title=f"{name}: {verdict}{error}, " + " -> ".join(f"M{m}" for m in result.modules_visited),
    )
    plot_actuators(
        table.column("time_s").to_numpy(),
        actuator_array(table, "meas"),
        run_dir / "actuators.png",
        labels=[f"A{i}" for i in range(layout.n_actuators)],
        title="measured actuator heights",
    )


def _progress(show: bool, timeout_s: float) -> tuple[Any, Callable[[str, float], None]]:
    if not show:
        return NullProgress(), lambda phase, time_s: None
    from rich.progress import Progress, TextColumn, TimeElapsedColumn

    progress = Progress(
        TextColumn("[bold]{task.description:<40}"),
        TextColumn("sim {task.fields[sim_time]:6.1f} s of at most {task.fields[limit]:g} s"),
        TimeElapsedColumn(),
    )
    task = progress.add_task("starting", total=None, sim_time=0.0, limit=timeout_s)

    def advance(phase: str, time_s: float) -> None:
        progress.update(task, description=phase, sim_time=time_s)

    return progress, advance

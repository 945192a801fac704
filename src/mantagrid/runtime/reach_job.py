"""A reach task as a job: run folder, progress display, optional video, figures.

The caller builds the platform (the simulation for the CLI) and passes it in.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.platform.base import Platform
from mantagrid.plotting import plot_actuators, plot_top_view
from mantagrid.progress import EpisodeProgress, NullProgress
from mantagrid.recording import RunFolder, RunRecorder, StepSample
from mantagrid.recording.recorder import Recorder
from mantagrid.runtime.figures import draw_figures
from mantagrid.runtime.reach import ReachConfig, ReachResult, ReachTask, run_reach
from mantagrid.runtime.sheet_recording import AUTO, sheet_recorder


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
    recorders: Sequence[Recorder] = ()
    """More recorders of the run (a live viewer)."""
    sheet_every: int = AUTO
    """Record the fabric's mesh every N periods (``AUTO``: the default rate; 0: off)."""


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
    if options.video and render is None:
        raise ConfigError("this platform cannot render: --video needs the simulation")
    name = options.name or f"reach-{task.obj.name}"
    with (
        RunFolder(root=options.runs_dir, name=name, config=config, seed=options.seed) as folder,
        contextlib.ExitStack() as stack,
    ):
        progress: EpisodeProgress | NullProgress = (
            EpisodeProgress(limit_s=options.config.timeout_s)
            if options.show_progress
            else NullProgress()
        )
        stack.enter_context(progress)
        sample = StepSample()  # what the figures draw: read back, a large grid's run is slow
        recorders: list[Recorder] = [RunRecorder(folder), progress, sample, *options.recorders]
        sheet = sheet_recorder(platform, folder, options.sheet_every)
        if sheet is not None:
            recorders.append(stack.enter_context(sheet))
        if options.video and render is not None:
            from mantagrid.video import FrameRecorder, VideoWriter

            fps = max(1, int(round(1.0 / platform.control_period_s)))
            video = stack.enter_context(VideoWriter(folder.path_for("video.mp4"), fps=fps))
            recorders.append(FrameRecorder(video, render))
        result = run_reach(platform, task, options.config, seed=options.seed, recorders=recorders)
        stack.close()
        folder.trajectory.flush()
        summary = {**result.to_dict(), "run_dir": str(folder.path)}
        folder.write_summary(summary)
        if options.figures:
            failed = draw_figures(
                lambda: reach_figures(
                    folder.path,
                    platform.layout,
                    result,
                    options.config.threshold_m,
                    sample,
                    platform.dead_actuators.ids,
                ),
                folder.path,
            )
            if failed is not None:
                with contextlib.suppress(Exception):  # the disk may be what failed
                    folder.write_summary({**summary, "figures": failed})
    return result, folder.path


def reach_figures(
    run_dir: Path,
    layout: Layout,
    result: ReachResult,
    threshold_m: float,
    sample: StepSample,
    dead_actuators: tuple[int, ...] = (),
) -> None:
    """``trajectory.png`` (start, target, threshold circle) and ``actuators.png``, drawn from
    the run's step sample."""
    name = result.object_name
    verdict = "reached" if result.success else result.outcome.replace("_", " ")
    error = "" if result.final_error_m is None else f", error {100 * result.final_error_m:.1f} cm"
    plot_top_view(
        layout,
        {name: sample.track(name)},
        run_dir / "trajectory.png",
        starts={name: result.start},
        targets={name: result.target},
        threshold_m=threshold_m,
        title=f"{name}: {verdict}{error}, " + " -> ".join(f"M{m}" for m in result.modules_visited),
        dead_actuators=dead_actuators,
    )
    plot_actuators(
        sample.times(),
        sample.heights(),
        run_dir / "actuators.png",
        labels=[f"A{i}" for i in range(layout.n_actuators)],
        title="measured actuator heights",
    )

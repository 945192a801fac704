"""A multi-object run as a job: run folder (steps, events, arbitrations), progress, figure."""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mantagrid.platform.base import Platform
from mantagrid.plotting import plot_top_view
from mantagrid.progress import EpisodeProgress, NullProgress
from mantagrid.recording import RunFolder, RunRecorder, StepSample
from mantagrid.recording.recorder import Recorder
from mantagrid.runtime.figures import draw_figures
from mantagrid.runtime.parallel import MultiResult, ObjectTask, run_parallel
from mantagrid.runtime.reach import ReachConfig
from mantagrid.runtime.sheet_recording import AUTO, sheet_recorder


@dataclass(frozen=True)
class MultiJobOptions:
    tasks: Sequence[ObjectTask]
    config: ReachConfig
    policy: str = "same-module"
    seed: int = 0
    runs_dir: Path = Path("runs")
    name: str = "run"
    show_progress: bool = True
    recorders: Sequence[Recorder] = ()
    """More recorders of the run (a live viewer)."""
    sheet_every: int = AUTO
    """Record the fabric's mesh every N periods (``AUTO``: the default rate; 0: off)."""


def run_multi_job(platform: Platform, options: MultiJobOptions) -> tuple[MultiResult, Path]:
    config = {
        "job": "multi-object run",
        "policy": options.policy,
        "tasks": [
            {
                "object": t.obj.to_dict(),
                "start": list(t.start),
                "target": list(t.target),
                "parked": t.parked,
            }
            for t in options.tasks
        ],
        "reach": options.config.to_dict(),
        "seed": options.seed,
        "platform": platform.describe(),
    }
    with (
        RunFolder(root=options.runs_dir, name=options.name, config=config, seed=options.seed) as w,
        contextlib.ExitStack() as stack,
    ):
        progress: EpisodeProgress | NullProgress = (
            EpisodeProgress(width=60) if options.show_progress else NullProgress()
        )
        stack.enter_context(progress)
        sample = StepSample()  # what the figure draws: read back, a large grid's run is slow
        recorders: list[Recorder] = [RunRecorder(w, name_sources=True), progress, sample]
        sheet = sheet_recorder(platform, w, options.sheet_every)
        if sheet is not None:
            recorders.append(stack.enter_context(sheet))
        result = run_parallel(
            platform,
            options.tasks,
            options.config,
            policy=options.policy,
            seed=options.seed,
            recorders=[*recorders, *options.recorders],
        )
        stack.close()
        w.trajectory.flush()
        summary: dict[str, Any] = {
            "success": result.success,
            "makespan": result.makespan,
            "plans": [p.to_dict() for p in result.plans],
            "arbitrations": result.arbitrations,
            "time_s": result.time_s,
            "objects": result.to_list(),
        }
        w.write_summary(summary)
        failed = draw_figures(lambda: _figure(w.path, platform, options, result, sample), w.path)
        if failed is not None:
            with contextlib.suppress(Exception):  # the disk may be what failed
                w.write_summary({**summary, "figures": failed})
    return result, w.path


def _figure(
    run_dir: Path,
    platform: Platform,
    options: MultiJobOptions,
    result: MultiResult,
    sample: StepSample,
) -> None:
    """``trajectory.png``: every object's track, start and target (from the step sample)."""
    tracks = {t.name: sample.track(t.name) for t in options.tasks}
    verdicts = ", ".join(
        [f"{n} {'ok' if r.success else r.outcome}" for n, r in result.results.items()]
        + [f"{n} parked" for n in result.parked]
    )
    plot_top_view(
        platform.layout,
        tracks,
        run_dir / "trajectory.png",
        starts={t.name: t.start for t in options.tasks},
        targets={t.name: t.target for t in options.tasks if not t.parked},
        threshold_m=options.config.threshold_m,
        title=f"{len(options.tasks)} objects: {verdicts}"[:90],
    )

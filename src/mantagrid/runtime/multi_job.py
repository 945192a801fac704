"""A multi-object run as a job: run folder (steps, events, arbitrations), progress, figure."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mantagrid.control.arbiter import ArbitrationRecord
from mantagrid.logs import RunWriter, object_track, read_trajectory
from mantagrid.platform.base import Observation, Platform
from mantagrid.plotting import plot_top_view
from mantagrid.progress import NullProgress
from mantagrid.runtime.parallel import MultiResult, ObjectTask, run_parallel
from mantagrid.runtime.reach import ActuatorRequest, ReachConfig, TaskEvent


@dataclass(frozen=True)
class MultiJobOptions:
    tasks: Sequence[ObjectTask]
    config: ReachConfig
    policy: str = "same-module"
    seed: int = 0
    runs_dir: Path = Path("runs")
    name: str = "run"
    show_progress: bool = True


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
    with RunWriter(root=options.runs_dir, name=options.name, config=config, seed=options.seed) as w:
        progress, update = _progress(options.show_progress)

        def on_step(
            obs: Observation,
            requests: Mapping[str, ActuatorRequest],
            records: list[ArbitrationRecord],
        ) -> None:
            w.log_step(obs, obs.applied_commands)
            for event in obs.events:
                w.log_event(event.kind, event.message, time_s=event.time_s, **event.data)
            for record in records:
                w.log_event(
                    "arbitration",
                    f"A{record.actuator}: {record.winner} over {', '.join(record.losers)}",
                    time_s=obs.time_s,
                    **record.to_dict(),
                )
            update(obs.time_s, {n: r.role for n, r in requests.items()})

        def on_event(name: str, event: TaskEvent) -> None:
            w.log_event(
                event.kind,
                f"{name}: {event.message}",
                time_s=event.time_s,
                object=name,
                **event.data,
            )

        with progress:
            result = run_parallel(
                platform,
                options.tasks,
                options.config,
                policy=options.policy,
                seed=options.seed,
                on_step=on_step,
                on_event=on_event,
            )
        w.flush()
        summary: dict[str, Any] = {
            "success": result.success,
            "makespan": result.makespan,
            "plans": [p.to_dict() for p in result.plans],
            "arbitrations": result.arbitrations,
            "time_s": result.time_s,
            "objects": result.to_list(),
        }
        w.write_summary(summary)
        table = read_trajectory(w.path)
        tracks = {t.name: object_track(table, t.name)[:, :2] for t in options.tasks}
        verdicts = ", ".join(
            f"{n} {'ok' if r.success else r.outcome}" for n, r in result.results.items()
        )
        plot_top_view(
            platform.layout,
            tracks,
            w.path / "trajectory.png",
            starts={t.name: t.start for t in options.tasks},
            targets={t.name: t.target for t in options.tasks if not t.parked},
            threshold_m=options.config.threshold_m,
            title=f"{len(options.tasks)} objects: {verdicts}"[:90],
        )
    return result, w.path


def _progress(show: bool) -> tuple[Any, Any]:
    if not show:
        return NullProgress(), lambda t, roles: None
    from rich.progress import Progress, TextColumn, TimeElapsedColumn

    progress = Progress(
        TextColumn("[bold]{task.description:<60}"),
        TextColumn("sim {task.fields[sim_time]:6.1f} s"),
        TimeElapsedColumn(),
    )
    task = progress.add_task("starting", total=None, sim_time=0.0)

    def update(time_s: float, roles: Mapping[str, str]) -> None:
        text = " ".join(f"{n}:{r}" for n, r in roles.items())
        progress.update(task, description=text[:60], sim_time=time_s)

    return progress, update

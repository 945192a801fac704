"""Run reach tasks on the simulated platform for an experiment trial, with a run folder."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.layout import Layout
from mantagrid.logs import RunWriter
from mantagrid.objects import resolve_object
from mantagrid.platform.base import Observation
from mantagrid.platform.registry import create_platform
from mantagrid.plotting import plot_top_view
from mantagrid.runtime.reach import (
    ActuatorRequest,
    ReachConfig,
    ReachResult,
    TaskEvent,
    run_reach_sequence,
)


@dataclass
class Crossing:
    """The object seen in a new module: where it was when the tracker saw the change."""

    src: int
    dst: int
    x: float
    y: float
    time_s: float


@dataclass
class SimulatedRun:
    results: list[ReachResult]
    track: np.ndarray
    """(N, 3): time, x, y of every valid tracked pose, one per control step."""
    roles: list[str]
    crossings: list[Crossing] = field(default_factory=list)
    run_dir: Path | None = None


def simulate_reach_sequence(
    *,
    grid: str,
    object_name: str,
    start: tuple[float, float],
    targets: list[tuple[float, float]],
    config: ReachConfig,
    seed: int,
    runs_dir: Path,
    name: str,
    backend: str = "fabric",
    figure: bool = True,
) -> SimulatedRun:
    layout = Layout.from_grid(grid)
    spec = resolve_object(object_name)
    samples: list[tuple[float, float, float]] = []
    roles: list[str] = []
    crossings: list[Crossing] = []
    last_module: list[int | None] = [None]
    run_config = {
        "grid": grid,
        "object": spec.to_dict(),
        "start": list(start),
        "targets": [list(t) for t in targets],
        "reach": config.to_dict(),
        "backend": backend,
    }
    with (
        RunWriter(root=runs_dir, name=name, config=run_config, seed=seed) as writer,
        create_platform(backend, layout) as platform,
    ):

        def on_step(obs: Observation, request: ActuatorRequest, events: list[TaskEvent]) -> None:
            writer.log_step(obs, obs.applied_commands)
            for event in events:
                writer.log_event(event.kind, event.message, time_s=event.time_s, **event.data)
            pose = obs.objects[spec.name]
            if not pose.valid:
                return
            x, y = pose.xy
            samples.append((obs.time_s, x, y))
            roles.append(request.role)
            module = layout.module_at(x, y)
            previous = last_module[0]
            if module is not None and previous is not None and module != previous:
                crossings.append(Crossing(previous, module, x, y, obs.time_s))
            if module is not None:
                last_module[0] = module

        results = run_reach_sequence(
            platform, spec, start, targets, config, seed=seed, on_step=on_step
        )
        writer.write_summary({"legs": [r.to_dict() for r in results]})
        run_dir = writer.path
    track = np.array(samples, dtype=float).reshape(-1, 3)
    if figure and track.shape[0]:
        plot_top_view(
            layout,
            {spec.name: track[:, 1:]},
            run_dir / "trajectory.png",
            starts={spec.name: start},
            targets={spec.name: targets[-1]},
            threshold_m=config.threshold_m,
            title=f"{name}: " + ", ".join(r.outcome for r in results),
        )
    return SimulatedRun(results, track, roles, crossings, run_dir)


def leg_summary(results: list[ReachResult], n_legs: int) -> dict[str, Any]:
    """Success of all legs, the last leg's final error, total time, transfers, retries."""
    success = len(results) == n_legs and all(r.success for r in results)
    last = results[-1] if results else None
    return {
        "success": success,
        "outcome": "reached" if success else (last.outcome if last else "not run"),
        "final_error_m": last.final_error_m if last else None,
        "time_s": sum(r.time_s for r in results),
        "transfers": sum(r.transfers for r in results),
        "retries": sum(r.retries for r in results),
    }

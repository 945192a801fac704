"""Reach tasks on a simulated backend for an experiment trial, with a run folder."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import resolve_object
from mantagrid.platform.registry import create_platform
from mantagrid.plotting import plot_top_view
from mantagrid.recording import RunFolder, RunRecorder
from mantagrid.recording.recorder import StepRecord
from mantagrid.runtime.reach import ReachConfig, ReachResult, run_reach_sequence


@dataclass
class Crossing:
    """The object seen in a new module: where it was when the tracker saw the change."""

    src: int
    dst: int
    x: float
    y: float
    time_s: float


@dataclass
class TrackProbe:
    """A loop recorder that keeps one object's valid tracked positions, the phase of its
    program at each, and every module change the tracker saw."""

    layout: Layout
    name: str
    samples: list[tuple[float, float, float]] = field(default_factory=list)
    phases: list[str] = field(default_factory=list)
    crossings: list[Crossing] = field(default_factory=list)
    _module: int | None = None

    def record_step(self, step: StepRecord) -> None:
        obs = step.observation
        pose = obs.objects[self.name]
        if not pose.valid:
            return
        x, y = pose.xy
        self.samples.append((obs.time_s, x, y))
        request = step.requests.get(self.name)
        self.phases.append(request.phase if request is not None else "")
        module = self.layout.module_at(x, y)
        if module is not None and self._module is not None and module != self._module:
            self.crossings.append(Crossing(self._module, module, x, y, obs.time_s))
        if module is not None:
            self._module = module

    def record_event(self, event: Event, source: str | None) -> None:
        return None

    def track(self) -> np.ndarray:
        """(N, 3): time, x, y of every valid tracked pose, one per control step."""
        return np.array(self.samples, dtype=float).reshape(-1, 3)


@dataclass
class SimulatedRun:
    results: list[ReachResult]
    track: np.ndarray
    """(N, 3): time, x, y of every valid tracked pose, one per control step."""
    phases: list[str]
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
    backend_options: Mapping[str, Any] | None = None,
    figure: bool = True,
) -> SimulatedRun:
    """One object from ``start`` to each of ``targets`` in turn on a fresh ``backend``."""
    layout = Layout.from_grid(grid)
    spec = resolve_object(object_name)
    probe = TrackProbe(layout, spec.name)
    run_config = {
        "grid": grid,
        "object": spec.to_dict(),
        "start": list(start),
        "targets": [list(t) for t in targets],
        "reach": config.to_dict(),
        "backend": backend,
        "backend_options": dict(backend_options or {}),
    }
    with (
        RunFolder(root=runs_dir, name=name, config=run_config, seed=seed) as folder,
        create_platform(backend, layout, backend_options) as platform,
    ):
        results = run_reach_sequence(
            platform,
            spec,
            start,
            targets,
            config,
            seed=seed,
            recorders=[RunRecorder(folder), probe],
        )
        folder.write_summary({"legs": [r.to_dict() for r in results]})
        run_dir = folder.path
    track = probe.track()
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
    return SimulatedRun(results, track, probe.phases, probe.crossings, run_dir)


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

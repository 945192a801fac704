"""Throughput of many independent surface episodes at once, on all cores.

Draws ``--tasks`` reach tasks of the randomized reach suite (its seed, grids 1x1 to 6x6,
catalogue and custom objects; ``mantagrid.experiments.reach_suite``) and runs each as one
closed-loop reach episode on the surface backend, without run folders: first one after
another in this process, then on a pool of 2, 3, ... ``--workers`` processes (one platform
per task, tasks handed out one at a time). For each it prints the wall time, the simulated
time per wall second (the throughput), the speed-up over one process and the efficiency per
process, and checks that every pool gave the same outcomes as the serial run (the episodes
are deterministic).

``mujoco.rollout`` does not fit this loop: the tiles and the controller need Python between
control periods, and rollout steps a given control sequence. Processes do.

Usage::

    python benchmarks/surface_throughput.py [--tasks 16] [--workers N(cores)]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from dataclasses import dataclass

os.environ.setdefault("OMP_NUM_THREADS", "1")

from mantagrid.experiments.reach_suite.experiment import (
    SUITE_SEED,
    TIMEOUT_BASE_S,
    TIMEOUT_PER_HOP_S,
)
from mantagrid.experiments.reach_suite.tasks import GRIDS, SuiteTask, draw_tasks
from mantagrid.layout import Layout
from mantagrid.objects import resolve_object
from mantagrid.platform.surface import SurfacePlatform
from mantagrid.runtime.reach import ReachTask, run_reach
from mantagrid.runtime.tuning import platform_reach_config


@dataclass(frozen=True)
class Episode:
    index: int
    outcome: str
    simulated_s: float


def run_task(task: SuiteTask) -> Episode:
    """One suite task as a closed-loop reach on a fresh surface platform."""
    layout = Layout.from_grid(task.grid)
    with SurfacePlatform(layout) as platform:
        config = platform_reach_config(
            platform,
            mode="closed-loop",
            timeout_s=TIMEOUT_BASE_S + TIMEOUT_PER_HOP_S * task.hops,
        )
        spec = resolve_object(task.object_spec)
        result = run_reach(platform, ReachTask(spec, task.start, task.target), config, seed=0)
    return Episode(task.index, result.outcome, result.time_s)


def run_all(tasks: list[SuiteTask], workers: int) -> tuple[float, list[Episode]]:
    """Wall time and episodes (in task order) of all tasks on ``workers`` processes."""
    t0 = time.perf_counter()
    if workers == 1:
        episodes = [run_task(task) for task in tasks]
    else:
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            episodes = list(pool.imap_unordered(run_task, tasks, chunksize=1))
    wall = time.perf_counter() - t0
    return wall, sorted(episodes, key=lambda e: e.index)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--tasks", type=int, default=16)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    tasks = draw_tasks(args.tasks, SUITE_SEED, GRIDS)
    print(
        f"{len(tasks)} reach-suite tasks (seed {SUITE_SEED}) on the surface backend, closed "
        f"loop; {os.cpu_count()} cores; process pools start with 'spawn' (imports included)"
    )
    print(
        f"{'processes':>9} {'wall s':>7} {'sim s':>7} {'sim s / wall s':>15} "
        f"{'speed-up':>9} {'per process':>12} {'same outcomes':>14}"
    )
    serial_wall, serial = run_all(tasks, 1)
    simulated = sum(e.simulated_s for e in serial)
    print(
        f"{1:>9} {serial_wall:>7.1f} {simulated:>7.0f} {simulated / serial_wall:>14.1f}x "
        f"{1.0:>8.2f}x {1.0:>12.2f} {'-':>14}",
        flush=True,
    )
    for workers in range(2, max(2, args.workers) + 1):
        wall, episodes = run_all(tasks, workers)
        same = [e.outcome for e in episodes] == [e.outcome for e in serial]
        speedup = serial_wall / wall
        print(
            f"{workers:>9} {wall:>7.1f} {simulated:>7.0f} {simulated / wall:>14.1f}x "
            f"{speedup:>8.2f}x {speedup / workers:>12.2f} {'yes' if same else 'NO':>14}",
            flush=True,
        )
    reached = sum(e.outcome == "reached" for e in serial)
    print(f"  {reached} of {len(serial)} tasks reached")


if __name__ == "__main__":
    main()

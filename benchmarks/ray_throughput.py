"""Trials per minute on this machine: the local executor (``--jobs`` 1 and 2) and Ray (a
local instance with 1 and 2 workers), on the same fixed set of quick trials.

The trials are the quick subsets of ``--experiments`` (default: ``passing`` and
``target-reaching``, 8 trials) on the surface backend, each configuration into a fresh
folder (so every trial runs). For Ray the start of the local instance is timed apart and
the rate is given both without it and with it (what a single run pays). The load average
is printed before and after: on a shared machine the figures move with it. Usage::

    python benchmarks/ray_throughput.py [--experiments passing,target-reaching]
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

from mantagrid.experiments import get_experiment
from mantagrid.experiments.executors import LocalExecutor, TrialExecutor
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.runner import run_trials


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def sweep(names: list[str], executor: TrialExecutor, out: Path) -> int:
    """Run the quick trials of ``names`` on ``executor`` into ``out``; how many ran."""
    count = 0
    for name in names:
        experiment = get_experiment(name)
        options = ExperimentOptions(quick=True, backend="surface", out_dir=out / name)
        trials = experiment.trials(options)
        run_trials(trials, experiment.run_trial, out / name, show_progress=False, executor=executor)
        count += len(trials)
    return count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--experiments", default="passing,target-reaching")
    args = parser.parse_args()
    names = [n.strip() for n in args.experiments.split(",") if n.strip()]

    print(f"Python {platform.python_version()}, {os.cpu_count()} CPUs; load before: {load()}")
    results: list[tuple[str, int, float, float]] = []  # label, trials, run s, start s
    with tempfile.TemporaryDirectory() as tmp:
        for jobs in (1, 2):
            start = time.perf_counter()
            n = sweep(names, LocalExecutor(jobs), Path(tmp) / f"local-{jobs}")
            results.append((f"local --jobs {jobs}", n, time.perf_counter() - start, 0.0))
        for workers in (1, 2):
            from mantagrid.experiments.ray_executor import RayExecutor

            executor = RayExecutor(workers)  # a local instance with `workers` CPUs
            try:
                start = time.perf_counter()
                executor.connect()
                started = time.perf_counter() - start
                start = time.perf_counter()
                n = sweep(names, executor, Path(tmp) / f"ray-{workers}")
                results.append(
                    (
                        f"ray, {workers} worker{'s' if workers > 1 else ''}",
                        n,
                        time.perf_counter() - start,
                        started,
                    )
                )
            finally:
                executor.close()
    base = results[0][1] / results[0][2]
    print(f"load after: {load()}\n")
    print("| executor | trials | start s | run s | trials/min | with start | vs local --jobs 1 |")
    print("|---|---|---|---|---|---|---|")
    for label, n, run_s, start_s in results:
        rate = 60 * n / run_s
        with_start = 60 * n / (run_s + start_s)
        print(
            f"| {label} | {n} | {start_s:.1f} | {run_s:.1f} | {rate:.1f} | {with_start:.1f} "
            f"| {n / run_s / base:.2f}x |"
        )


if __name__ == "__main__":
    main()

"""The randomized reach suite: success per object, per hop count and per grid, time to target
(median, p95), final error and the failures' outcomes, printed.

It runs ``mantagrid experiment reach-suite`` (tasks drawn from a fixed seed over grids 1x1 to
6x6: catalogue and custom objects, starts anywhere in a module, targets at least 5 cm inside
one; ``mantagrid.experiments.reach_suite``) and prints its tables; the rows, tables and run
folders go to ``--out`` (resumable: run it again to finish a stopped suite). Usage::

    python benchmarks/reach_suite.py [--backend surface|fabric] [--tasks 100] [--grid RxC]
        [--mode closed-loop|timed] [--jobs 2] [--seed S] [--out runs/reach-suite-<backend>]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mantagrid.experiments import get_experiment
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.runner import run_experiment


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", default="surface", choices=("surface", "fabric"))
    parser.add_argument("--tasks", type=int, default=100)
    parser.add_argument("--grid", default=None)
    parser.add_argument("--mode", default="closed-loop", choices=("closed-loop", "timed"))
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--seed", type=int, default=None, help="draw seed (default the suite's)")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path(f"runs/reach-suite-{args.backend}")
    options = ExperimentOptions(
        backend=args.backend,
        repeats=args.tasks,
        grid=args.grid,
        mode=args.mode,
        jobs=args.jobs,
        out_dir=out,
        draw_seed=args.seed,
    )
    report = run_experiment(get_experiment("reach-suite"), options)
    print(report.table_markdown)
    print()
    print(report.comparison)
    print(f"\nrows, tables and run folders in {out}")


if __name__ == "__main__":
    main()

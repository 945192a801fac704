"""Wall time of a whole ``mantagrid reach`` on each backend, as a user runs it.

Runs the same task (default: a sphere from M0's centre to (0.5, -0.5) m on 3x3, closed
loop) as a fresh ``mantagrid reach`` process on the surface and on the fabric backend, with
and without the run's figures, and prints each process's wall time (start-up, imports, model
build, settle, the episode, the run folder, the figures), the simulated time of the episode,
and the fabric / surface ratio of wall times measured in this run. Then it times the parts
of one surface reach in this process, to say where its wall time goes.

Usage::

    python benchmarks/reach_wall.py [--grid 3x3] [--target 0.5,-0.5] [--object sphere]
        [--skip-fabric]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

CLI = "from mantagrid.cli import main; main()"


def run_cli(args: list[str]) -> tuple[float, dict[str, Any]]:
    """Wall time of one ``mantagrid reach ... --json`` process, and its JSON report."""
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", CLI, "reach", *args, "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - t0
    try:
        report = json.loads(done.stdout)
    except json.JSONDecodeError:
        raise SystemExit(f"mantagrid reach failed:\n{done.stdout}\n{done.stderr}") from None
    return wall, report


def parts_of_a_surface_reach(grid: str, obj: str, target: tuple[float, float], runs: Path) -> None:
    """Where the wall time of one surface reach goes, timed in this process."""
    t0 = time.perf_counter()
    from mantagrid.layout import Layout
    from mantagrid.objects import resolve_object
    from mantagrid.platform.registry import create_platform
    from mantagrid.runtime.reach import ReachTask
    from mantagrid.runtime.reach_job import ReachJobOptions, run_reach_job
    from mantagrid.runtime.tuning import platform_reach_config

    t_import = time.perf_counter() - t0
    layout = Layout.from_grid(grid)
    t0 = time.perf_counter()
    platform = create_platform("surface", layout, {})
    t_build = time.perf_counter() - t0
    spec = resolve_object(obj)
    options = ReachJobOptions(
        task=ReachTask(spec, layout.module_center(0), target),
        config=platform_reach_config(platform, mode="closed-loop"),
        runs_dir=runs,
        show_progress=False,
        figures=False,
    )
    t0 = time.perf_counter()
    result, _ = run_reach_job(platform, options)
    t_job = time.perf_counter() - t0
    print(
        f"  in one process: imports {t_import:.2f} s, platform {t_build:.2f} s, "
        f"reach job without figures {t_job:.2f} s for {result.time_s:.1f} s simulated "
        f"({result.time_s / t_job:.0f}x real time)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--grid", default="3x3")
    parser.add_argument("--target", default="0.5,-0.5")
    parser.add_argument("--object", default="sphere")
    parser.add_argument("--skip-fabric", action="store_true")
    args = parser.parse_args()
    backends = ["surface"] if args.skip_fabric else ["surface", "fabric"]
    with tempfile.TemporaryDirectory() as runs:
        common = ["--grid", args.grid, "--object", args.object, "--target", args.target]
        common += ["--runs-dir", runs]
        print(f"mantagrid reach {' '.join(common[:6])} (closed loop), one process each")
        print(f"{'backend':>8} {'figures':>8} {'wall s':>7} {'sim s':>6} {'outcome':>10}")
        walls: dict[tuple[str, bool], float] = {}
        for figures in (False, True):
            for backend in backends:
                flag = "--figures" if figures else "--no-figures"
                wall, report = run_cli([*common, "--backend", backend, flag])
                walls[backend, figures] = wall
                print(
                    f"{backend:>8} {'yes' if figures else 'no':>8} {wall:>7.2f} "
                    f"{float(report['time_s']):>6.1f} {report['outcome']!s:>10}",
                    flush=True,
                )
        if not args.skip_fabric:
            for figures in (False, True):
                ratio = walls["fabric", figures] / walls["surface", figures]
                print(
                    f"  fabric / surface wall time, figures {'on' if figures else 'off'}: "
                    f"{ratio:.1f}x"
                )
        target = tuple(float(v) for v in args.target.split(","))
        parts_of_a_surface_reach(args.grid, args.object, (target[0], target[1]), Path(runs))


if __name__ == "__main__":
    main()

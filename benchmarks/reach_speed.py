"""Wall time of whole reach tasks on the MuJoCo fabric platform, and simulated / wall time.

Runs the default reach tasks of the target-reaching experiment (sphere and puck; 2x2 from
M0 to M3, 3x3 from M0 to the centre module M4) in both passing modes, and prints for each:
the outcome, simulated task time, wall time, and the ratio simulated / wall (the real-time
factor of the whole executor: physics, tracker, controllers; the wall time includes building
the model at the reset). Usage::

    python benchmarks/reach_speed.py [--grids 2x2,3x3] [--objects sphere,puck]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from mantagrid.experiments.target_reaching import task_for
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.fabric import FabricPlatform
from mantagrid.runtime.reach import ReachConfig, ReachTask, run_reach


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", default="2x2,3x3")
    parser.add_argument("--objects", default="sphere,puck")
    parser.add_argument("--modes", default="timed,closed-loop")
    args = parser.parse_args()
    print(
        f"{'grid':5} {'object':8} {'mode':12} {'outcome':18} {'sim s':>7} {'wall s':>7} "
        f"{'sim/wall':>8}"
    )
    for grid in args.grids.split(","):
        layout = Layout.from_grid(grid)
        start, target = task_for(grid)
        for name in args.objects.split(","):
            for mode in args.modes.split(","):
                with FabricPlatform(layout) as platform:
                    t1 = time.perf_counter()
                    result = run_reach(
                        platform,
                        ReachTask(get_object(name), start, target),
                        ReachConfig(mode=mode),
                    )
                    wall = time.perf_counter() - t1
                print(
                    f"{grid:5} {name:8} {mode:12} {result.outcome:18} {result.time_s:7.1f} "
                    f"{wall:7.1f} {result.time_s / wall:8.2f}"
                )


if __name__ == "__main__":
    main()

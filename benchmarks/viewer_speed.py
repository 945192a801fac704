"""What the live viewer costs: a backend's control loop with and without the viewer.

For each backend and grid, one sphere at M0's centre under a slow tilt, runs the episode
loop for ``--seconds`` of simulated time (as fast as possible, no browser connected) bare
and with a :class:`~mantagrid.viewer.live.LiveViewer` as a recorder, interleaved, best of
``--repeats``; prints periods per second, the real-time factor (simulated s / wall s) and the
viewer's cost per control period. A page open in a browser on the same machine costs more
(its rendering shares the CPU): ``scripts/viewer_screenshots.py`` prints the factor the page
showed. Usage::

    python benchmarks/viewer_speed.py [--backends fabric,surface,mock] [--grids 2x2]
        [--seconds 5] [--repeats 2]
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE
from mantagrid.platform.base import PlacedObject, Platform, Scene
from mantagrid.platform.registry import create_platform
from mantagrid.recording.recorder import Recorder
from mantagrid.runtime.loop import run_episode
from mantagrid.runtime.programs import GeneratorProgram, ProgramGenerator, request
from mantagrid.viewer.live import LiveViewer
from mantagrid.viewer.server import start_server


def _tilt(layout: Layout, periods: int) -> ProgramGenerator:
    yield request("tilt", "position", {})
    actuators = layout.actuators_of(0)
    for k in range(periods):
        h = 0.05 * math.sin(2 * math.pi * k / 40)
        yield request("tilt", "position", {actuators[0]: h, actuators[3]: -h})


def _once(platform: Platform, periods: int, recorders: list[Recorder]) -> float:
    layout = platform.layout
    observation = platform.reset(
        Scene((PlacedObject(CATALOGUE["sphere"], *layout.module_center(0)),))
    )
    start = time.perf_counter()
    run_episode(
        platform,
        [GeneratorProgram("tilt", _tilt(layout, periods))],
        observation,
        max_steps=periods + 1,
        recorders=recorders,
    )
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backends", default="fabric,surface,mock")
    parser.add_argument("--grids", default="2x2")
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    server = start_server("127.0.0.1", 0)
    print(f"{'backend':<8} {'grid':<5} {'bare RTF':>9} {'viewer RTF':>11} {'viewer ms/period':>17}")
    try:
        for backend in args.backends.split(","):
            for grid in args.grids.split(","):
                with create_platform(backend, Layout.from_grid(grid)) as platform:
                    periods = int(round(args.seconds / platform.control_period_s))
                    viewer = LiveViewer(server, platform, [CATALOGUE["sphere"]], speed=None)
                    bare, viewed = math.inf, math.inf
                    for _ in range(args.repeats):
                        bare = min(bare, _once(platform, periods, []))
                        viewed = min(viewed, _once(platform, periods, [viewer]))
                    viewer.close()
                sim = periods * platform.control_period_s
                cost_ms = 1000 * (viewed - bare) / periods
                print(
                    f"{backend:<8} {grid:<5} {sim / bare:>9.2f} {sim / viewed:>11.2f} "
                    f"{cost_ms:>17.1f}"
                )
    finally:
        server.stop()


if __name__ == "__main__":
    main()

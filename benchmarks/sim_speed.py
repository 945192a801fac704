"""Speed of the MuJoCo fabric platform on one core.

For 1x1, 2x2, 3x3 and 4x4 modules with one sphere at M0's centre, at the default fidelity,
prints physics steps per second and the real-time factor (RTF = simulated s / wall s) of

- a bare ``mj_step`` loop on the platform's model, and
- the full Platform control loop (``FabricPlatform.apply`` at 10 Hz: tracker at 120 Hz,
  event scan, observation),

from the same starting state with the same commands (a slow tilt back and forth), and the
ratio of the two (the Platform's overhead), for each sheet asked for (``taut``, the first
sheet; ``draped:N``, the paper's draped sheet at N cells per module; ``draped``, at its
default resolution), with each sheet's speed relative to the first one. Usage::

    python benchmarks/sim_speed.py [--seconds 4] [--repeats 3] [--grids 1x1,2x2,3x3,4x4]
        [--sheets taut,draped:4,draped]
"""

from __future__ import annotations

import argparse
import copy
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco
import numpy as np

from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig
from mantagrid.platform.fabric.config import DrapedSheet


def _commands(layout: Layout, k: int) -> np.ndarray:
    """A gentle tilt of the whole platform that swings back and forth every 2 s."""
    phase = np.sin(2 * np.pi * k / 20)
    return 0.05 * phase * layout.actuator_positions[:, 0] / max(layout.width_m / 2, 1e-9)


def sheet_config(name: str) -> FabricPlatformConfig:
    """``taut``, ``draped`` or ``draped:N`` as a fabric config."""
    kind, _, cells = name.partition(":")
    if kind == "taut":
        return FabricPlatformConfig.taut()
    if kind != "draped":
        raise SystemExit(f"unknown sheet {name!r}: use taut, draped or draped:N")
    if not cells:
        return FabricPlatformConfig.draped()
    n = int(cells)
    sheet = DrapedSheet(cells_per_module=n, drape_cells_per_module=max(16, n))
    return FabricPlatformConfig(fabric=sheet)


def bench(grid: str, seconds: float, repeats: int, sheet: str = "taut") -> dict[str, float]:
    layout = Layout.from_grid(grid)
    platform = FabricPlatform(layout, sheet_config(sheet))
    scene = Scene((PlacedObject(get_object("sphere"), *layout.module_center(0)),))
    periods = int(round(seconds / platform.control_period_s))
    commands = [_commands(layout, k) for k in range(periods)]

    def bare_loop() -> float:
        platform.reset(scene)
        data = copy.copy(platform.data)  # a deep copy: the platform's state is untouched
        ctrl = platform.built.actuator_ctrl
        substeps = int(round(platform.control_period_s / platform.model.opt.timestep))
        t0 = time.perf_counter()
        for k in range(periods):
            data.ctrl[ctrl] = commands[k]
            mujoco.mj_step(platform.model, data, nstep=substeps)
        return time.perf_counter() - t0

    def platform_loop() -> float:
        platform.reset(scene)
        t0 = time.perf_counter()
        for k in range(periods):
            platform.apply(commands[k])
        return time.perf_counter() - t0

    platform_loop()  # warm-up: caches, CPU clock
    bare_walls, platform_walls = [], []
    for _ in range(repeats):  # interleaved, best of each: the least disturbed run
        bare_walls.append(bare_loop())
        platform_walls.append(platform_loop())
    model = platform.model
    steps = periods * int(round(platform.control_period_s / model.opt.timestep))
    bare_wall, platform_wall = min(bare_walls), min(platform_walls)
    result = {
        "nflexvert": float(model.nflexvert),
        "bare_steps_per_s": steps / bare_wall,
        "bare_rtf": steps * model.opt.timestep / bare_wall,
        "platform_steps_per_s": steps / platform_wall,
        "platform_rtf": steps * model.opt.timestep / platform_wall,
        "overhead": platform_wall / bare_wall - 1.0,
    }
    platform.close()
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated seconds per run")
    parser.add_argument("--grids", default="1x1,2x2,3x3,4x4")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved runs, best kept")
    parser.add_argument("--sheets", default="taut,draped", help="taut, draped, draped:N")
    args = parser.parse_args()
    print(
        f"mujoco {mujoco.__version__}, one thread, {args.seconds:g} s simulated per loop, "
        f"best of {args.repeats} interleaved runs after a warm-up"
    )
    header = (
        f"{'grid':>5} {'sheet':>10} {'verts':>6} {'bare steps/s':>13} {'bare RTF':>9} "
        f"{'Platform steps/s':>17} {'Platform RTF':>13} {'overhead':>9} {'vs first':>9}"
    )
    print(header)
    print("-" * len(header))
    sheets = [s.strip() for s in args.sheets.split(",") if s.strip()]
    for grid in args.grids.split(","):
        first = None
        for sheet in sheets:
            r = bench(grid.strip(), args.seconds, args.repeats, sheet)
            first = first or r["platform_rtf"]
            print(
                f"{grid:>5} {sheet:>10} {r['nflexvert']:>6.0f} {r['bare_steps_per_s']:>13.0f} "
                f"{r['bare_rtf']:>9.2f} {r['platform_steps_per_s']:>17.0f} "
                f"{r['platform_rtf']:>13.2f} {r['overhead']:>8.1%} "
                f"{r['platform_rtf'] / first:>8.2f}x",
                flush=True,
            )


if __name__ == "__main__":
    main()

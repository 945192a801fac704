"""Speed of the reduced-order surface platform against the MuJoCo fabric platform, one core.

For three scenes,

- ``2x2``: one sphere at M0's centre,
- ``3x3-2obj``: a sphere at M0's centre and a puck at M8's centre,
- ``9x9-81``: 81 spheres, one at every module centre (s0 .. s80),

prints the real-time factor (RTF = simulated s / wall s of the ``Platform.apply`` loop; the
reset, which builds the model and settles the scene, is not timed) of ``SurfacePlatform``
and ``FabricPlatform`` side by side under the same commands (a gentle wave travelling along x
that keeps every actuator moving, amplitude 0.05 m), the surface's speed-up over the fabric
(both measured in this run), and how many objects each run reported off the platform (a
sanity check: a fast scene that drops its objects is no result). Then it prints the targets
of the issue, PASS or MISS with the measured figure (printed, not asserted).

The surface runs a warm-up and then ``--repeats`` runs, best kept; the fabric, slow on the
large grid, runs ``--fabric-repeats`` times (default once; its reset, which settles the
fabric for ~2 s of simulated time, warms the caches and the CPU clock). Runs of the two
backends are interleaved. Usage::

    python benchmarks/surface_speed.py [--seconds 4] [--fabric-seconds 2] [--repeats 3]
        [--fabric-repeats 1] [--scenes 2x2,3x3-2obj,9x9-81] [--skip-fabric]
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco
import numpy as np
from numpy.typing import NDArray

from mantagrid.layout import Layout
from mantagrid.objects import get_object, with_name
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene
from mantagrid.platform.fabric import FabricPlatform
from mantagrid.platform.surface import SurfacePlatform

FloatArray = NDArray[np.float64]

WAVE_AMPLITUDE_M = 0.05
WAVE_PERIOD_STEPS = 20
OFF_PLATFORM = "object_off_platform"
SURFACE, FABRIC = "surface", "fabric"


@dataclass(frozen=True)
class Case:
    """One benchmark scene: a grid and the objects placed on it."""

    name: str
    grid: str
    objects: str
    """Short description for the table."""
    build: Callable[[Layout], Scene]


@dataclass(frozen=True)
class Measurement:
    """The best run of one backend on one scene."""

    backend: str
    timestep_s: float
    simulated_s: float
    wall_s: float
    off_platform: int
    """Objects reported off the platform (worst run)."""
    bare_rtf: float | None = None
    """Surface only: a bare ``mj_step`` loop on the same model (tiles frozen), for the share
    of MuJoCo in the time and as a reference of the machine's speed in this run."""

    @property
    def rtf(self) -> float:
        return self.simulated_s / self.wall_s


def _sphere_at_m0(layout: Layout) -> Scene:
    return Scene((PlacedObject(get_object("sphere"), *layout.module_center(0)),))


def _sphere_and_puck(layout: Layout) -> Scene:
    return Scene(
        (
            PlacedObject(get_object("sphere"), *layout.module_center(0)),
            PlacedObject(get_object("puck"), *layout.module_center(8)),
        )
    )


def _sphere_per_module(layout: Layout) -> Scene:
    sphere = get_object("sphere")
    return Scene(
        tuple(
            PlacedObject(with_name(sphere, f"s{m}"), *layout.module_center(m))
            for m in range(layout.n_modules)
        )
    )


CASES: dict[str, Case] = {
    case.name: case
    for case in (
        Case("2x2", "2x2", "sphere", _sphere_at_m0),
        Case("3x3-2obj", "3x3", "sphere+puck", _sphere_and_puck),
        Case("9x9-81", "9x9", "81 spheres", _sphere_per_module),
    )
}


def wave_commands(layout: Layout, periods: int) -> list[FloatArray]:
    """A gentle wave along x for control steps 0 .. periods - 1 (every actuator moves)."""
    x = np.asarray(layout.actuator_positions, dtype=np.float64)[:, 0]
    spatial = 3.0 * x / max(layout.width_m, 1e-9)
    return [
        WAVE_AMPLITUDE_M * np.sin(2.0 * np.pi * k / WAVE_PERIOD_STEPS + spatial)
        for k in range(periods)
    ]


def make_platform(backend: str, layout: Layout) -> tuple[Platform, float]:
    """The platform of ``backend`` and its physics step (s)."""
    if backend == SURFACE:
        surface = SurfacePlatform(layout)
        return surface, surface.config.timestep_s
    fabric = FabricPlatform(layout)
    return fabric, fabric.config.timestep_s


def off_platform(observations: Sequence[Observation]) -> int:
    """How many distinct objects the observations report off the platform."""
    return len(
        {
            str(event.data.get("object", event.message))
            for obs in observations
            for event in obs.events
            if event.kind == OFF_PLATFORM
        }
    )


def timed_run(
    platform: Platform, scene: Scene, commands: Sequence[FloatArray]
) -> tuple[float, int]:
    """Reset (untimed), then the timed apply loop: (wall s, objects off the platform)."""
    observations = [platform.reset(scene)]
    t0 = time.perf_counter()
    for command in commands:
        observations.append(platform.apply(command))
    wall = time.perf_counter() - t0
    return wall, off_platform(observations)


class Runner:
    """One backend on one scene: runs the loop and keeps the best wall time."""

    def __init__(self, backend: str, layout: Layout, scene: Scene, seconds: float) -> None:
        self.backend = backend
        self.scene = scene
        self.platform, self.timestep_s = make_platform(backend, layout)
        periods = int(round(seconds / self.platform.control_period_s))
        self.simulated_s = periods * self.platform.control_period_s
        self.commands = wave_commands(layout, periods)
        self.walls: list[float] = []
        self.off = 0

    def run(self, keep: bool = True) -> None:
        wall, off = timed_run(self.platform, self.scene, self.commands)
        self.off = max(self.off, off)
        if keep:
            self.walls.append(wall)

    def bare_rtf(self) -> float | None:
        """Simulated / wall time of bare ``mj_step`` calls on the surface model (best of 3)."""
        if not isinstance(self.platform, SurfacePlatform):
            return None
        self.platform.reset(self.scene)
        model = self.platform.model
        steps = int(round(self.simulated_s / model.opt.timestep))
        best = float("inf")
        for _ in range(3):
            data = copy.copy(self.platform.data)
            t0 = time.perf_counter()
            for _ in range(steps):
                mujoco.mj_step(model, data)
            best = min(best, time.perf_counter() - t0)
        return self.simulated_s / best

    def result(self) -> Measurement:
        bare = self.bare_rtf()
        self.platform.close()
        return Measurement(
            self.backend, self.timestep_s, self.simulated_s, min(self.walls), self.off, bare
        )


def bench(case: Case, args: argparse.Namespace) -> list[Measurement]:
    """Measure the surface (and unless skipped the fabric) on ``case``, runs interleaved."""
    layout = Layout.from_grid(case.grid)
    scene = case.build(layout)
    surface = Runner(SURFACE, layout, scene, args.seconds)
    fabric = None if args.skip_fabric else Runner(FABRIC, layout, scene, args.fabric_seconds)
    surface.run(keep=False)  # warm-up: caches, CPU clock
    fabric_repeats = 0 if fabric is None else args.fabric_repeats
    for i in range(max(args.repeats, fabric_repeats)):
        if i < args.repeats:
            surface.run()
        if fabric is not None and i < fabric_repeats:
            fabric.run()
    results = [surface.result()]
    if fabric is not None:
        results.append(fabric.result())
    return results


HEADER = (
    f"{'scene':>9} {'backend':>8} {'grid':>5} {'objects':>12} {'step ms':>8} {'sim s':>6} "
    f"{'wall s':>8} {'RTF':>8} {'speed-up':>9} {'off':>4} {'bare mj_step RTF':>17}"
)


def format_row(case: Case, m: Measurement, fabric: Measurement | None) -> str:
    speedup = f"{m.rtf / fabric.rtf:>8.1f}x" if m.backend == SURFACE and fabric is not None else ""
    return (
        f"{case.name:>9} {m.backend:>8} {case.grid:>5} {case.objects:>12} "
        f"{m.timestep_s * 1e3:>8g} {m.simulated_s:>6g} {m.wall_s:>8.3f} {m.rtf:>7.2f}x "
        f"{speedup:>9} {m.off_platform:>4} "
        + (f"{m.bare_rtf:>16.1f}x" if m.bare_rtf is not None else f"{'':>17}")
    )


def target_lines(surface: dict[str, Measurement]) -> list[str]:
    """The issue's targets for the surface backend, PASS or MISS with the measured figure."""
    lines = []
    for name, text, rtf_min, step_max in (
        ("3x3-2obj", "3x3 with two objects >= 50x real time", 50.0, None),
        ("9x9-81", "9x9 with 81 spheres >= 20x real time at a physics step <= 10 ms", 20.0, 0.01),
    ):
        m = surface.get(name)
        if m is None:
            lines.append(f"  {text}: not run")
            continue
        met = m.rtf >= rtf_min and (step_max is None or m.timestep_s <= step_max + 1e-12)
        lines.append(
            f"  {text}: {'PASS' if met else 'MISS'} "
            f"(measured {m.rtf:.1f}x at {m.timestep_s * 1e3:g} ms, "
            f"{m.off_platform} off the platform)"
        )
    return lines


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated s, surface")
    parser.add_argument("--fabric-seconds", type=float, default=2.0, help="simulated s, fabric")
    parser.add_argument("--repeats", type=int, default=3, help="surface runs, best kept")
    parser.add_argument("--fabric-repeats", type=int, default=1, help="fabric runs, best kept")
    parser.add_argument("--scenes", default=",".join(CASES), help="comma list of scenes")
    parser.add_argument("--skip-fabric", action="store_true", help="surface only")
    args = parser.parse_args()
    unknown = [s for s in _scene_names(args.scenes) if s not in CASES]
    if unknown:
        parser.error(f"unknown scene(s) {', '.join(unknown)}; known: {', '.join(CASES)}")
    if args.repeats < 1 or args.fabric_repeats < 1:
        parser.error("--repeats and --fabric-repeats must be at least 1")
    return args


def _scene_names(text: str) -> list[str]:
    return [name.strip() for name in text.split(",") if name.strip()]


def main() -> None:
    args = parse_args()
    fabric_text = (
        "fabric skipped"
        if args.skip_fabric
        else f"fabric {args.fabric_seconds:g} s x best of {args.fabric_repeats}"
    )
    print(
        f"mujoco {mujoco.__version__}, OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}; "
        f"surface {args.seconds:g} s simulated x best of {args.repeats} after a warm-up, "
        f"{fabric_text}; RTF of the apply loop (reset not timed); "
        f"off = objects reported {OFF_PLATFORM}"
    )
    print(HEADER)
    print("-" * len(HEADER))
    surface: dict[str, Measurement] = {}
    for name in _scene_names(args.scenes):
        case = CASES[name]
        results = bench(case, args)
        fabric = next((m for m in results if m.backend == FABRIC), None)
        for m in results:
            print(format_row(case, m, fabric), flush=True)
        surface[name] = results[0]
    print()
    print("targets (surface backend):")
    for line in target_lines(surface):
        print(line)


if __name__ == "__main__":
    main()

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

For the surface it also runs, from the same start,

- the **replay**: the loop's own tiles, recorded step by step in an untimed run, stepped
  again by ``mujoco.rollout`` (MuJoCo's C loop, no Python per step). Without the cloth's
  sideways motion it ends in the loop's state to the bit (printed: ``replay diff``), so it
  is the physics of exactly the loop's motion, and ``loop / replay`` is the share of the
  loop's wall time that is MuJoCo's (1.0: no overhead). The targets use it. With the
  cloth's motion (the draped sheet's default surface since 0.7) the loop also shifts the
  objects' velocities into the cloth's frame around every step, which rollout cannot:
  the replay steps the same tiles without those shifts, so its state drifts from the
  loop's (the diff is printed) while its contacts, and so its cost, stay the same.
  ``--surface-params FILE`` measures other parameters (for instance the draped sheet's
  without the cloth's motion, ``src/mantagrid/data/surface-draped-2x2.yaml``).
- a **bare** ``mj_step`` loop with the tiles frozen where the reset left them: a scene at
  rest, whose contacts cost MuJoCo less per step than the moving scene's (``loop / bare``,
  the figure of 0.6 and before, mixes the loop's overhead with that difference);
- the step-by-step tile placement (``--tile-update step``-style, the loop before the
  period planning).

The surface runs a warm-up and then ``--repeats`` runs of each variant, interleaved, best
kept (this shared machine's speed changes by up to 2x within a minute: only figures from
the same run compare); the fabric, slow on the large grid, runs ``--fabric-repeats`` times
(default once; its reset, which settles the fabric for ~2 s of simulated time, warms the
caches and the CPU clock). Usage::

    python benchmarks/surface_speed.py [--seconds 4] [--fabric-seconds 2] [--repeats 3]
        [--fabric-repeats 1] [--scenes 2x2,3x3-2obj,9x9-81] [--skip-fabric]
        [--surface-params FILE]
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
from mujoco import rollout
from numpy.typing import NDArray

from mantagrid.layout import Layout
from mantagrid.objects import get_object, with_name
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene
from mantagrid.platform.fabric import FabricPlatform
from mantagrid.platform.surface import SurfaceConfig, SurfacePlatform
from mantagrid.platform.surface.tiles import TilePlan
from mantagrid.surface.params import SurfaceParams, load_params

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
    """Surface only: a bare ``mj_step`` loop on the same model (tiles frozen)."""
    replay_rtf: float | None = None
    """Surface only: the loop's own tile motion stepped by ``mujoco.rollout``."""
    replay_diff_m: float | None = None
    """Largest difference of the replay's final ``qpos`` from the loop's (0: the same)."""
    step_rtf: float | None = None
    """Surface only: the same loop with the tiles placed before every physics step."""

    @property
    def overhead_share(self) -> float | None:
        """loop / replay: the share of the loop's wall time that is MuJoCo's."""
        return None if self.replay_rtf is None else self.rtf / self.replay_rtf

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


def make_platform(
    backend: str,
    layout: Layout,
    tile_update: str = "period",
    surface_params: SurfaceParams | None = None,
) -> tuple[Platform, float]:
    """The platform of ``backend`` and its physics step (s); the surface with
    ``surface_params`` (default: its default parameters)."""
    if backend == SURFACE:
        surface = SurfacePlatform(layout, SurfaceConfig(tile_update=tile_update), surface_params)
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


TILE_CONTROLS = int(mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT)
FULL_PHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS


@dataclass(frozen=True)
class Recording:
    """One untimed run of the loop: its start, the tiles of every step, its end."""

    initial_state: FloatArray
    warmstart: FloatArray
    tiles: FloatArray
    """(steps, 7 * tiles): mocap positions then quaternions, as rollout's controls."""
    final_qpos: FloatArray


def record_tiles(
    platform: SurfacePlatform, scene: Scene, commands: Sequence[FloatArray]
) -> Recording:
    """Run the loop once, keeping the tiles its planner gives every physics step."""
    platform.reset(scene)
    model, data = platform.model, platform.data
    initial = np.empty(mujoco.mj_stateSize(model, FULL_PHYSICS))
    mujoco.mj_getState(model, data, initial, FULL_PHYSICS)
    warmstart = data.qacc_warmstart.copy()
    planner = platform.tile_planner
    if planner is None:
        raise SystemExit("the replay needs the period tiles (tile_update='period')")
    plan = planner.plan
    rows: list[FloatArray] = []

    def recording_plan(*args: object, **kwargs: object) -> TilePlan:
        tiles = plan(*args, **kwargs)  # type: ignore[arg-type]
        steps = tiles.positions.shape[0]
        rows.append(
            np.concatenate(
                [tiles.positions.reshape(steps, -1), tiles.quaternions.reshape(steps, -1)], axis=1
            )
        )
        return tiles

    planner.plan = recording_plan  # type: ignore[method-assign]
    try:
        for command in commands:
            platform.apply(command)
    finally:
        del planner.plan  # the class's method again
    return Recording(initial, warmstart, np.concatenate(rows), data.qpos.copy())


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

    def __init__(
        self,
        backend: str,
        layout: Layout,
        scene: Scene,
        seconds: float,
        tile_update: str = "period",
        surface_params: SurfaceParams | None = None,
    ) -> None:
        self.backend = backend
        self.scene = scene
        self.platform, self.timestep_s = make_platform(backend, layout, tile_update, surface_params)
        periods = int(round(seconds / self.platform.control_period_s))
        self.simulated_s = periods * self.platform.control_period_s
        self.commands = wave_commands(layout, periods)
        self.walls: list[float] = []
        self.bare_walls: list[float] = []
        self.replay_walls: list[float] = []
        self.replay_diff_m: float | None = None
        self._recording: Recording | None = None
        self.off = 0

    def run(self, keep: bool = True) -> None:
        wall, off = timed_run(self.platform, self.scene, self.commands)
        self.off = max(self.off, off)
        if keep:
            self.walls.append(wall)

    def run_bare(self) -> None:
        """Bare ``mj_step`` calls on the surface model, as many as the loop's steps."""
        assert isinstance(self.platform, SurfacePlatform)
        self.platform.reset(self.scene)
        model = self.platform.model
        data = copy.copy(self.platform.data)
        steps = int(round(self.simulated_s / model.opt.timestep))
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(model, data)
        self.bare_walls.append(time.perf_counter() - t0)

    def run_replay(self) -> None:
        """The loop's own tiles stepped again by ``mujoco.rollout`` from the same start (the
        first call records them in an untimed run of the loop)."""
        assert isinstance(self.platform, SurfacePlatform)
        if self._recording is None:
            self._recording = record_tiles(self.platform, self.scene, self.commands)
        recording = self._recording
        model = self.platform.model
        data = mujoco.MjData(model)
        t0 = time.perf_counter()
        states, _ = rollout.rollout(
            model,
            data,
            recording.initial_state,
            recording.tiles[None],
            control_spec=TILE_CONTROLS,
            initial_warmstart=recording.warmstart,
        )
        self.replay_walls.append(time.perf_counter() - t0)
        qpos = states[0, -1, 1 : 1 + model.nq]  # the FULLPHYSICS state: time, then qpos
        self.replay_diff_m = float(np.max(np.abs(qpos - recording.final_qpos), initial=0.0))

    def result(self, step: Runner | None = None) -> Measurement:
        bare = self.simulated_s / min(self.bare_walls) if self.bare_walls else None
        replay = self.simulated_s / min(self.replay_walls) if self.replay_walls else None
        step_rtf = None if step is None else step.simulated_s / min(step.walls)
        self.platform.close()
        return Measurement(
            self.backend,
            self.timestep_s,
            self.simulated_s,
            min(self.walls),
            self.off,
            bare,
            replay,
            self.replay_diff_m,
            step_rtf,
        )


def bench(case: Case, args: argparse.Namespace) -> list[Measurement]:
    """Measure the surface (period and step tiles, bare ``mj_step``) and unless skipped the
    fabric on ``case``, runs interleaved."""
    layout = Layout.from_grid(case.grid)
    scene = case.build(layout)
    params = None if args.surface_params is None else load_params(args.surface_params)
    surface = Runner(SURFACE, layout, scene, args.seconds, surface_params=params)
    step = Runner(SURFACE, layout, scene, args.seconds, tile_update="step", surface_params=params)
    fabric = None if args.skip_fabric else Runner(FABRIC, layout, scene, args.fabric_seconds)
    surface.run(keep=False)  # warm-up: caches, CPU clock
    step.run(keep=False)
    fabric_repeats = 0 if fabric is None else args.fabric_repeats
    for i in range(max(args.repeats, fabric_repeats)):
        if i < args.repeats:
            surface.run()
            surface.run_bare()
            surface.run_replay()
            step.run()
        if fabric is not None and i < fabric_repeats:
            fabric.run()
    results = [surface.result(step)]
    step.platform.close()
    if fabric is not None:
        results.append(fabric.result())
    return results


HEADER = (
    f"{'scene':>9} {'backend':>8} {'grid':>5} {'objects':>12} {'step ms':>8} {'sim s':>6} "
    f"{'wall s':>8} {'RTF':>8} {'speed-up':>9} {'off':>4} {'replay RTF':>10} "
    f"{'loop/replay':>11} {'replay diff':>11} {'bare RTF':>9} {'loop/bare':>9} "
    f"{'step-tiles RTF':>14}"
)


def format_row(case: Case, m: Measurement, fabric: Measurement | None) -> str:
    speedup = f"{m.rtf / fabric.rtf:>8.1f}x" if m.backend == SURFACE and fabric is not None else ""
    row = (
        f"{case.name:>9} {m.backend:>8} {case.grid:>5} {case.objects:>12} "
        f"{m.timestep_s * 1e3:>8g} {m.simulated_s:>6g} {m.wall_s:>8.3f} {m.rtf:>7.2f}x "
        f"{speedup:>9} {m.off_platform:>4}"
    )
    if m.bare_rtf is None or m.replay_rtf is None or m.overhead_share is None:
        return row
    step = "" if m.step_rtf is None else f"{m.step_rtf:>13.1f}x"
    return row + (
        f" {m.replay_rtf:>9.1f}x {m.overhead_share:>11.2f} {m.replay_diff_m or 0.0:>11.1e}"
        f" {m.bare_rtf:>8.1f}x {m.rtf / m.bare_rtf:>9.2f} {step:>14}"
    )


def target_lines(surface: dict[str, Measurement]) -> list[str]:
    """The targets for the surface backend, PASS or MISS with the measured figure."""
    lines = []
    for name, text, minimum, share in (
        ("3x3-2obj", "3x3: Platform loop / its replay in MuJoCo >= 0.8", 0.8, True),
        ("9x9-81", "9x9 with 81 spheres: Platform loop / its replay >= 0.8", 0.8, True),
        ("9x9-81", "9x9 with 81 spheres >= 40x real time on one core", 40.0, False),
    ):
        m = surface.get(name)
        if m is None:
            lines.append(f"  {text}: not run")
            continue
        value = (m.overhead_share or 0.0) if share else m.rtf
        lines.append(
            f"  {text}: {'PASS' if value >= minimum else 'MISS'} (measured "
            f"{value:.2f}{'' if share else 'x'} at a {m.timestep_s * 1e3:g} ms step, "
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
    parser.add_argument(
        "--surface-params", default=None, help="surface parameter file (default: the default)"
    )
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
        f"{fabric_text}; surface parameters {args.surface_params or 'the default'}; "
        "RTF of the apply loop (reset not timed); "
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

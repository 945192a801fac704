"""How long a run's figures take on a large grid: reading the data back, then drawing.

The reach job draws ``trajectory.png`` (top view, the object's track) and ``actuators.png``
(every actuator's measured height). On a 64x64 grid a run has 4225 actuators, so its
trajectory has 12 675 actuator columns, and a part is written every second of wall time.
This prints, for a run of ``--steps`` control steps on ``--grid``,

- ``read back``: reading the trajectory's time, track and heights from a run folder (what
  the job's figures did before; they now draw from a :class:`~mantagrid.recording.StepSample`
  kept during the run, and ``sample`` is the time of feeding it every step);
- ``top view`` and ``actuators``: drawing each figure from those arrays, in a fresh
  interpreter, with the code on the path ("after") and, with ``--before-src DIR``, with an
  older checkout's ``src`` ("before"; e.g. ``/work/main/src``).

The run is synthetic (a track across the grid, a few actuators moving, the others still)
and written with ``--parts`` trajectory parts, unless ``--run-dir`` names a real run folder
to read (its track and heights are then drawn). Timings are printed, not asserted. Usage::

    python benchmarks/run_figures.py [--grid 64x64] [--steps 343] [--parts 20]
        [--run-dir RUN] [--before-src DIR]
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

import numpy as np

from mantagrid.layout import Layout

NAME = "sphere"


def _synthetic(layout: Layout, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, a track from M0 towards the grid's centre, heights with a few actuators busy."""
    times = 0.1 * np.arange(steps)
    s = np.linspace(0.0, 1.0, steps)
    x0, y0 = layout.module_center(0)
    track = np.column_stack([x0 * (1 - 0.2 * s), y0 * (1 - 0.2 * s) + 0.05 * np.sin(20 * s)])
    heights = np.zeros((steps, layout.n_actuators))
    for k, a in enumerate(range(0, min(layout.n_actuators, 40), 3)):
        heights[:, a] = 0.1 * np.sin(times + k) * np.exp(-(((s - k / 14) / 0.1) ** 2))
    return times, track, heights


def _write_run(
    root: Path,
    layout: Layout,
    times: np.ndarray,
    track: np.ndarray,
    heights: np.ndarray,
    parts: int,
) -> tuple[Path, float]:
    """A run folder's trajectory with ``parts`` parts; returns it and the seconds it took."""
    from mantagrid.platform.base import Observation, TrackedPose
    from mantagrid.recording import TrajectoryWriter

    directory = root / "trajectory"
    writer = TrajectoryWriter(directory, flush_interval_s=float("inf"))
    per_part = max(1, -(-len(times) // parts))
    start = time.perf_counter()
    for k, t in enumerate(times):
        pose = TrackedPose(
            NAME, np.array([*track[k], 0.7]), np.array([1.0, 0.0, 0.0, 0.0]), True, float(t)
        )
        writer.append(Observation(float(t), {NAME: pose}, heights[k], heights[k]), heights[k])
        if (k + 1) % per_part == 0:
            writer.flush()
    writer.close()
    return root, time.perf_counter() - start


def _read_back(run_dir: Path) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], float]:
    from mantagrid.recording import actuator_array, object_track, read_trajectory

    start = time.perf_counter()
    table = read_trajectory(run_dir)
    times = table.column("time_s").to_numpy()
    track = object_track(table, NAME)
    heights = actuator_array(table, "meas")
    return (times, track, heights), time.perf_counter() - start


def _sample_time(times: np.ndarray, track: np.ndarray, heights: np.ndarray) -> float:
    """Seconds spent feeding a StepSample every step (the after path, during the run)."""
    from mantagrid.platform.base import Observation, TrackedPose
    from mantagrid.recording import StepRecord, StepSample

    steps = [
        StepRecord(
            Observation(
                float(t),
                {NAME: TrackedPose(NAME, np.array([*track[k], 0.7]), np.ones(4), True, float(t))},
                heights[k],
                heights[k],
            ),
            heights[k],
        )
        for k, t in enumerate(times)
    ]
    sample = StepSample()
    start = time.perf_counter()
    for step in steps:
        sample.record_step(step)
    sample.times(), sample.track(NAME), sample.heights()
    return time.perf_counter() - start


def _worker(data: Path, grid: str, out: Path) -> None:
    import matplotlib.backends.backend_agg
    import matplotlib.figure  # noqa: F401  (imported before the clock starts)

    from mantagrid.plotting import plot_actuators, plot_top_view

    arrays = np.load(data)
    layout = Layout.from_grid(grid)
    times, track, heights = arrays["times"], arrays["track"], arrays["heights"]
    result = {}
    start = time.perf_counter()
    plot_top_view(
        layout,
        {NAME: track},
        out / "trajectory.png",
        starts={NAME: track[0]},
        targets={NAME: track[-1]},
        threshold_m=0.03,
        title="benchmark",
    )
    result["top view"] = time.perf_counter() - start
    start = time.perf_counter()
    plot_actuators(
        times,
        heights,
        out / "actuators.png",
        labels=[f"A{i}" for i in range(layout.n_actuators)],
        title="measured actuator heights",
    )
    result["actuators"] = time.perf_counter() - start
    print(json.dumps(result))


def _draw(src: Path, data: Path, grid: str, out: Path) -> dict[str, float]:
    out.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(
        [sys.executable, __file__, "--worker", str(data), "--grid", grid, "--out", str(out)],
        env={**os.environ, "PYTHONPATH": str(src)},
        capture_output=True,
        text=True,
        check=True,
    )
    result: dict[str, float] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", default="64x64")
    parser.add_argument("--steps", type=int, default=343, help="a 34 s reach at 10 Hz")
    parser.add_argument("--parts", type=int, default=20)
    parser.add_argument("--run-dir", type=Path, default=None)
    parser.add_argument("--before-src", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=None, help="keep the figures here")
    parser.add_argument("--worker", type=Path, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker is not None:
        _worker(args.worker, args.grid, args.out)
        return

    layout = Layout.from_grid(args.grid)
    with tempfile.TemporaryDirectory(prefix="mantagrid-figures-") as tmp:
        root = Path(tmp)
        if args.run_dir is not None:
            run_dir, source = args.run_dir, f"run folder {args.run_dir}"
        else:
            times, track, heights = _synthetic(layout, args.steps)
            run_dir, wrote = _write_run(root / "run", layout, times, track, heights, args.parts)
            source = (
                f"synthetic, {args.steps} steps in {args.parts} parts (written in {wrote:.1f} s)"
            )
        (times, track, heights), read_s = _read_back(run_dir)
        sample_s = _sample_time(times, track, heights)
        data = root / "arrays.npz"
        np.savez(data, times=times, track=track, heights=heights)
        out = args.out or root / "figures"
        here = Path(__file__).resolve().parents[1] / "src"
        after = _draw(here, data, args.grid, out / "after")
        before = (
            _draw(args.before_src.resolve(), data, args.grid, out / "before")
            if args.before_src
            else {}
        )

    print(f"figures of a {args.grid} run ({layout.n_actuators} actuators): {source}")
    print(f"before: {args.before_src or '-'}   after: {here}")
    print(f"{'stage':<12} {'before':>10} {'after':>10}")
    print(f"{'read back':<12} {read_s:>9.2f}s {'-':>10}   (after: figures drawn from the sample)")
    print(f"{'sample':<12} {'-':>10} {sample_s:>9.3f}s   (fed every step during the run)")
    for stage in ("top view", "actuators"):
        b = f"{before[stage]:.2f}s" if stage in before else "-"
        print(f"{stage:<12} {b:>10} {after[stage]:>9.2f}s")
    if before:
        total_b = read_s + before["top view"] + before["actuators"]
        total_a = sample_s + after["top view"] + after["actuators"]
        print(f"{'total':<12} {total_b:>9.2f}s {total_a:>9.2f}s")


if __name__ == "__main__":
    main()

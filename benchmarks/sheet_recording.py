"""What recording the fabric's mesh into a run folder costs (``recording/sheet.py``).

For each grid: build the fabric (``--fabric taut`` or ``draped``), reset it with a sphere,
step ``--periods`` control periods at level to measure the wall time of one period, then
feed a :class:`~mantagrid.recording.sheet.SheetRecorder` the platform's real vertices
(``fabric_vertices()``) for ``--samples`` samples and write them as one part. Prints, per
grid: vertices, bytes per sample, kilobytes per simulated second when a mesh is taken every
1, 5 and 10 periods, the time to take one sample, the time to write a part of one second's
samples (at 10 Hz), the wall time of a control period, and the share of the run's wall time
the recorder takes at the default rate (``default_every``: a mesh every 2 periods, sparser
where that would pass 32 KiB per simulated second). Timings are printed, not asserted. Usage::

    python benchmarks/sheet_recording.py [--grids 2x2,8x8] [--fabric taut] [--periods 5]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.fabric import FabricPlatform
from mantagrid.platform.registry import create_platform
from mantagrid.recording.recorder import StepRecord
from mantagrid.recording.sheet import SheetRecorder, default_every


def measure(grid: str, kind: str, periods: int, samples: int) -> dict[str, float]:
    layout = Layout.from_grid(grid)
    t = time.perf_counter()
    platform = create_platform("fabric", layout, {"fabric": kind})
    assert isinstance(platform, FabricPlatform)
    obs = platform.reset(Scene((PlacedObject(get_object("sphere"), *layout.module_center(0)),)))
    setup_s = time.perf_counter() - t
    t = time.perf_counter()
    for _ in range(periods):
        obs = platform.apply(np.zeros(layout.n_actuators))
    period_s = (time.perf_counter() - t) / max(periods, 1)
    faces = platform.built.sheet.triangles
    step = StepRecord(obs, np.zeros(layout.n_actuators))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "sheet"
        recorder = SheetRecorder(
            folder, platform.fabric_vertices, faces, every=1, flush_interval_s=1e9
        )
        t = time.perf_counter()
        for _ in range(samples):
            recorder.record_step(step)
        sample_s = (time.perf_counter() - t) / samples
        t = time.perf_counter()
        recorder.close()
        write_s = time.perf_counter() - t
        part_bytes = sum(p.stat().st_size for p in folder.glob("part-*.npz"))
        faces_bytes = (folder / "faces.npy").stat().st_size
    platform.close()
    per_sample = part_bytes / samples
    every = default_every(platform.built.sheet.n_vertices, platform.control_period_s)
    per_period_cost = sample_s + write_s / samples  # a part of `samples` samples
    return {
        "vertices": float(platform.built.sheet.n_vertices),
        "setup_s": setup_s,
        "bytes_per_sample": per_sample,
        "faces_kb": faces_bytes / 1024,
        "period_s": period_s,
        "sample_ms": 1000 * sample_s,
        "write_ms": 1000 * write_s * 10 / samples,  # a part holding one second at 10 Hz
        "every": float(every),
        "share_default": per_period_cost / (every * period_s),
        "periods_per_s": 1.0 / platform.control_period_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", default="2x2,8x8")
    parser.add_argument("--fabric", default="taut", choices=("taut", "draped"))
    parser.add_argument("--periods", type=int, default=5)
    parser.add_argument("--samples", type=int, default=50)
    args = parser.parse_args()
    print(
        f"{'grid':>5} {'verts':>6} {'B/sample':>9} {'KB/s @1':>8} {'KB/s @5':>8} "
        f"{'KB/s @10':>9} {'sample ms':>9} {'1 s part ms':>11} {'period ms':>9} "
        f"{'default':>7} {'KB/s':>6} {'share':>7}"
    )
    for grid in args.grids.split(","):
        r = measure(grid.strip(), args.fabric, args.periods, args.samples)
        rate = r["periods_per_s"] * r["bytes_per_sample"] / 1024
        print(
            f"{grid:>5} {r['vertices']:6.0f} {r['bytes_per_sample']:9.0f} {rate:8.1f} "
            f"{rate / 5:8.1f} {rate / 10:9.1f} {r['sample_ms']:9.3f} {r['write_ms']:11.2f} "
            f"{1000 * r['period_s']:9.1f} {'@' + str(int(r['every'])):>7} "
            f"{rate / r['every']:6.1f} {100 * r['share_default']:6.3f}%"
        )
        print(f"      (faces.npy {r['faces_kb']:.1f} KB once; build + reset {r['setup_s']:.1f} s)")


if __name__ == "__main__":
    main()

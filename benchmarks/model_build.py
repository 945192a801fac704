"""How long building the MuJoCo model of a platform takes, by grid size, on one core.

Times, for each grid,

- ``fabric taut``: ``build_model`` of the fabric backend with the taut sheet (the default),
  4 cells per module (layout -> sheet mesh -> MjSpec -> compiled MjModel);
- ``fabric draped``: the same with the paper's draped sheet, where its drape is shipped or
  already cached (computing a new drape is the drape's cost, not the builder's; such grids
  are skipped and say so);
- ``surface``: constructing ``SurfacePlatform`` and compiling its model with one sphere
  (the surface backend has no sheet in MuJoCo: this is mostly the surface shape's set-up).

Each case runs in a fresh interpreter (``--repeats`` times there, best kept). With
``--before-src DIR`` (a ``src`` folder of an older checkout, e.g. ``/work/main/src`` or a
``git worktree`` of the commit before the builder change), the same cases also run on that
code, side by side; without it, the "before" column quotes the figures issue 18 measured
with the old builder (marked ``*``). Usage::

    python benchmarks/model_build.py [--grids 2x2,4x4,8x8,12x12,16x16]
        [--draped-grids 2x2,4x4] [--surface-grids 2x2,4x4,8x8,16x16,32x32,64x64]
        [--repeats 1] [--before-src DIR] [--before-max-cells 300]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

ISSUE_BEFORE_S = {("fabric taut", "8x8"): 4.6, ("fabric taut", "12x12"): 22.0}
"""Build times issue 18 reported for the old builder (16x16: "over 60 s")."""
KINDS = ("fabric taut", "fabric draped", "surface")


def _time_case(kind: str, grid: str, repeats: int) -> float | str:
    """Best wall time of building one case, or why it was skipped."""
    from mantagrid.layout import Layout

    layout = Layout.from_grid(grid)
    best = float("inf")
    for _ in range(repeats):
        if kind == "surface":
            from mantagrid.objects import get_object
            from mantagrid.platform.surface import SurfacePlatform
            from mantagrid.platform.surface.builder import build_surface_model

            start = time.perf_counter()
            platform = SurfacePlatform(layout)
            build_surface_model(layout, platform.config, platform.params, (get_object("sphere"),))
        else:
            from mantagrid.platform.fabric import FabricPlatformConfig, build_model

            config = FabricPlatformConfig.for_sheet(kind.split()[1])
            fabric = config.fabric.model_copy(update={"cells_per_module": 4})
            config = config.model_copy(update={"fabric": fabric})
            if kind == "fabric draped" and not _drape_at_hand(layout, config):
                return "no cached drape"
            start = time.perf_counter()
            build_model(layout, config)
        best = min(best, time.perf_counter() - start)
    return best


def _drape_at_hand(layout: Any, config: Any) -> bool:
    from mantagrid.cloth import DrapeSettings
    from mantagrid.cloth.cache import drape_key, shipped_path, user_cache_dir

    sheet = config.fabric
    settings = DrapeSettings(cells_per_module=sheet.drape_cells_per_module)
    key = drape_key(layout, sheet.slack_ratio, settings)
    return shipped_path(key) is not None or (user_cache_dir() / f"{key}.npz").is_file()


def _worker(cases: list[tuple[str, str]], repeats: int) -> None:
    for kind, grid in cases:
        result = _time_case(kind, grid, repeats)
        print(json.dumps({"kind": kind, "grid": grid, "result": result}), flush=True)


def _run(
    src: Path, cases: list[tuple[str, str]], repeats: int
) -> dict[tuple[str, str], float | str]:
    """Time ``cases`` with the package at ``src``, one fresh interpreter per case."""
    out: dict[tuple[str, str], float | str] = {}
    env = {**os.environ, "PYTHONPATH": str(src)}
    for kind, grid in cases:
        done = subprocess.run(
            [sys.executable, __file__, "--worker", "--repeats", str(repeats), f"{kind}@{grid}"],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        if done.returncode != 0:
            out[(kind, grid)] = "failed: " + (done.stderr.strip().splitlines() or ["?"])[-1]
            continue
        row = json.loads(done.stdout.strip().splitlines()[-1])
        out[(kind, grid)] = row["result"]
    return out


def _cells(grid: str) -> int:
    rows, cols = (int(v) for v in grid.lower().split("x"))
    return rows * cols


def _fmt(value: float | str | None) -> str:
    if value is None:
        return "-"
    return f"{value:.2f} s" if isinstance(value, float) else value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", default="2x2,4x4,8x8,12x12,16x16")
    parser.add_argument("--draped-grids", default="2x2,4x4")
    parser.add_argument("--surface-grids", default="2x2,4x4,8x8,16x16,32x32,64x64")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--before-src", type=Path, default=None)
    parser.add_argument(
        "--before-max-cells",
        type=int,
        default=300,
        help="skip 'before' fabric cases over this many modules (the old builder is quadratic)",
    )
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("cases", nargs="*", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        pairs = [c.split("@") for c in args.cases]
        _worker([(kind, grid) for kind, grid in pairs], args.repeats)
        return

    def split(text: str) -> list[str]:
        return [g.strip() for g in text.split(",") if g.strip()]

    cases = [("fabric taut", g) for g in split(args.grids)]
    cases += [("fabric draped", g) for g in split(args.draped_grids)]
    cases += [("surface", g) for g in split(args.surface_grids)]
    here = Path(__file__).resolve().parents[1] / "src"
    after = _run(here, cases, args.repeats)
    before: dict[tuple[str, str], float | str] = {}
    if args.before_src is not None:
        old = [c for c in cases if c[0] == "surface" or _cells(c[1]) <= args.before_max_cells]
        before = _run(args.before_src.resolve(), old, args.repeats)
    else:
        before = {case: f"{s:.1f} s *" for case, s in ISSUE_BEFORE_S.items()}

    print(f"model build time, best of {args.repeats}, one fresh interpreter per case")
    print(f"after: {here}")
    print(f"before: {args.before_src or '* issue 18, measured earlier with the old builder'}")
    print(f"{'backend':<15} {'grid':>6} {'before':>16} {'after':>16} {'speed-up':>9}")
    for kind, grid in cases:
        b, a = before.get((kind, grid)), after[(kind, grid)]
        ratio = f"{b / a:8.1f}x" if isinstance(b, float) and isinstance(a, float) else ""
        print(f"{kind:<15} {grid:>6} {_fmt(b):>16} {_fmt(a):>16} {ratio:>9}")


if __name__ == "__main__":
    main()

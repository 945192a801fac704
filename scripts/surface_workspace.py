"""Which targets of a reach-suite run lie outside the draped surface's static workspace.

For every plane tilt within the actuators' stroke (a grid of tilts, the commands clipped as
the position controller's are) it finds the lowest point of a module's surface
(``mantagrid.surface.well.reachable_well_bottoms``, the shipped surface parameters unless
``--surface-params``); a target further than ``--margin`` (default the suite's 3 cm
threshold) from every such point is one no plane tilt puts the well under. It prints, per
folder, how many targets are so, and how many of the failed tasks. Usage::

    python scripts/surface_workspace.py docs/results/reach-suite-surface [more folders]
        [--surface-params FILE] [--margin 0.03] [--steps 41] [--twists 0,0.05,0.1,0.15]

``--twists``: every plane also with each of these twists (the corners of one diagonal down,
the other's up; the position controller's ``twist_curve``): the workspace of the plane and
the twist together (default: the plane alone).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from mantagrid.layout import Layout
from mantagrid.surface.params import default_params, load_params
from mantagrid.surface.well import distance_to_workspace, reachable_well_bottoms


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="reach-suite output folders")
    parser.add_argument("--surface-params", type=Path, default=None)
    parser.add_argument("--margin", type=float, default=0.03)
    parser.add_argument("--steps", type=int, default=41)
    parser.add_argument("--twists", default="0", help="twists in metres, comma-separated")
    args = parser.parse_args()
    params = load_params(args.surface_params) if args.surface_params else default_params()
    twists = tuple(float(t) for t in args.twists.split(","))
    bottoms = reachable_well_bottoms(params, steps=args.steps, twists_m=twists)
    print(
        f"well bottoms over {args.steps}x{args.steps} tilts, twists {args.twists} m: up to "
        f"{bottoms[:, 0].max():.3f} m along an axis, "
        f"{(bottoms[:, 0] + bottoms[:, 1]).max() / 2:.3f} m on each axis along a diagonal"
    )
    for folder in args.folders:
        rows = [json.loads(p.read_text()) for p in sorted((folder / "rows").glob("*.json"))]
        if not rows:
            print(f"{folder}: no rows")
            continue
        outside = failed = failed_outside = 0
        for row in rows:
            layout = Layout.from_grid(row["grid"])
            module = layout.module_of(*row["target"])
            offset = layout.to_module_frame(module, *row["target"])
            far = distance_to_workspace(bottoms, offset) > args.margin
            outside += far
            if not row["success"]:
                failed += 1
                failed_outside += far
        print(
            f"{folder}: {len(rows)} tasks, {outside} targets more than {args.margin:g} m from "
            f"every well bottom; {failed} failed, {failed_outside} of them such targets"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

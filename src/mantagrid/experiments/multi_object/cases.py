"""The multi-object cases: the paper's two and two larger ones beyond it."""

from __future__ import annotations

import random

from mantagrid.layout import Layout
from mantagrid.objects import get_object, with_name
from mantagrid.runtime.parallel import ObjectTask

MIX = ("sphere", "puck", "cube", "egg")
CASES = ("2x2-paper", "3x3-two-spheres", "4x4-four", "6x6-eight")
SEEDS = {"2x2-paper": 4, "3x3-two-spheres": 4}
"""The paper's cases run with several seeds (the controllers' dither): their outcome on the
fabric depends on it. The larger cases run once."""


def case_tasks(case: str) -> tuple[str, list[ObjectTask]]:
    """The grid and the tasks of a case."""
    if case == "2x2-paper":
        return "2x2", [
            ObjectTask(get_object("puck"), (-0.25, 0.25), (0.30, -0.20)),
            ObjectTask(get_object("sphere"), (0.25, -0.25), (0.20, 0.30)),
        ]
    if case == "3x3-two-spheres":
        sphere = get_object("sphere")
        return "3x3", [
            ObjectTask(with_name(sphere, "sphere-a"), (-0.50, 0.50), (0.55, 0.45)),
            ObjectTask(with_name(sphere, "sphere-b"), (0.50, -0.50), (-0.45, -0.55)),
        ]
    grid, count = {"4x4-four": ("4x4", 4), "6x6-eight": ("6x6", 8)}[case]
    layout = Layout.from_grid(grid)
    rng = random.Random(f"{case}")
    starts = rng.sample(range(layout.n_modules), count)
    targets = rng.sample(range(layout.n_modules), count)
    tasks = []
    for k, (s, t) in enumerate(zip(starts, targets, strict=True)):
        sx, sy = layout.module_center(s)
        tx, ty = layout.module_center(t)
        spec = with_name(get_object(MIX[k % len(MIX)]), f"{MIX[k % len(MIX)]}-{k}")
        tasks.append(ObjectTask(spec, (sx, sy), (tx + 0.05, ty - 0.05)))
    return grid, tasks

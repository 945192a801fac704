"""The reach suite's tasks, drawn from a seed: any object, any start, any target, any grid.

Each task is a grid (1x1 to 6x6 unless one is asked for), an object (a catalogue entry, or
one time in three a custom sphere, box or standing cylinder within the catalogue's sizes and
masses), a start anywhere inside a module (its footprint and 2 cm clear of the module's
edges) and a target at least 5 cm inside a module. Everything comes from one
``numpy.random.default_rng(seed)``: the same seed draws the same tasks on every machine.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE, ObjectSpec, resolve_object

GRIDS = ("1x1", "2x2", "3x3", "4x4", "5x5", "6x6")
TARGET_INSET_M = 0.05
"""A target is at least this far inside its module."""
START_CLEARANCE_M = 0.02
"""A start leaves this much besides the object's footprint to its module's edges."""
CUSTOM_SHARE = 1 / 3
MASS_RANGE_KG = (0.01, 0.12)
"""Custom objects' masses (the catalogue spans 5 g, the die, to 120 g, the apple)."""


@dataclass(frozen=True)
class SuiteTask:
    """One drawn task (platform frame, metres)."""

    index: int
    grid: str
    object_spec: str
    """A catalogue name or a spec string (``sphere:radius=0.028,mass=0.041``)."""
    start: tuple[float, float]
    target: tuple[float, float]

    @property
    def object_label(self) -> str:
        """The catalogue name, or ``custom-<shape>``."""
        name = self.object_spec.split(":", 1)[0]
        return name if ":" not in self.object_spec else f"custom-{name}"

    @property
    def hops(self) -> int:
        """Module hops of the shortest route (Manhattan)."""
        layout = Layout.from_grid(self.grid)
        a = layout.module_rc(layout.module_of(*self.start))
        b = layout.module_rc(layout.module_of(*self.target))
        return abs(a[0] - b[0]) + abs(a[1] - b[1])


def _custom(rng: np.random.Generator) -> str:
    mass = round(float(rng.uniform(*MASS_RANGE_KG)), 3)
    shape = str(rng.choice(["sphere", "box", "cylinder"]))
    if shape == "sphere":
        return f"sphere:radius={rng.uniform(0.015, 0.035):.3f},mass={mass}"
    if shape == "box":
        return f"box:size={rng.uniform(0.015, 0.06):.3f},mass={mass}"
    radius, height = rng.uniform(0.015, 0.035), rng.uniform(0.015, 0.04)
    return f"cylinder:radius={radius:.3f},height={height:.3f},mass={mass}"


def _point_in(
    rng: np.random.Generator, layout: Layout, module: int, inset: float
) -> tuple[float, float]:
    cx, cy = layout.module_center(module)
    half = layout.pitch_m / 2 - inset
    return (
        round(cx + float(rng.uniform(-half, half)), 4),
        round(cy + float(rng.uniform(-half, half)), 4),
    )


def draw_tasks(n: int, seed: int, grids: tuple[str, ...] = GRIDS) -> list[SuiteTask]:
    """``n`` tasks from ``seed`` over ``grids`` (see the module docstring)."""
    rng = np.random.default_rng(seed)
    names = list(CATALOGUE)
    tasks = []
    for index in range(n):
        grid = str(rng.choice(list(grids)))
        layout = Layout.from_grid(grid)
        text = _custom(rng) if rng.uniform() < CUSTOM_SHARE else str(rng.choice(names))
        spec: ObjectSpec = resolve_object(text)
        start_module = int(rng.integers(layout.n_modules))
        target_module = int(rng.integers(layout.n_modules))
        inset = spec.footprint_radius_m + START_CLEARANCE_M
        start = _point_in(rng, layout, start_module, inset)
        target = _point_in(rng, layout, target_module, TARGET_INSET_M)
        tasks.append(SuiteTask(index, grid, text, start, target))
    return tasks

"""Reach tasks for the learning environments: the object, its start and its target.

Pure helpers over :class:`~mantagrid.layout.Layout` and a NumPy generator (the
environment's ``np_random``), so the same seed gives the same tasks. A start lies anywhere
in a module at least ``start_margin_m`` from its edges; a target at least
``target_margin_m`` (5 cm by default) inside a module, and more than ``min_distance_m``
from the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec, catalogue_names, resolve_object

DEFAULT_OBJECT = "sphere"
TARGET_MARGIN_M = 0.05
"""The target lies at least this far inside its module."""


@dataclass(frozen=True)
class TaskSampler:
    """Draws reach tasks on ``layout``.

    ``obj``: a catalogue name, an object spec string, an :class:`ObjectSpec`, or None for a
    random catalogue object per task. ``target_in_start_module``: the target lies in the
    module the object starts in (position control only, no passing).
    """

    layout: Layout
    obj: ObjectSpec | None
    start_margin_m: float = TARGET_MARGIN_M
    target_margin_m: float = TARGET_MARGIN_M
    min_distance_m: float = 0.06
    target_in_start_module: bool = False

    def __post_init__(self) -> None:
        half = self.layout.pitch_m / 2
        for name in ("start_margin_m", "target_margin_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value < half):
                raise ConfigError(f"{name} must be in [0, {half:g}) m, got {value!r}")
        if not (math.isfinite(self.min_distance_m) and self.min_distance_m >= 0.0):
            raise ConfigError(f"min_distance_m must be >= 0, got {self.min_distance_m!r}")

    def object_for(self, rng: np.random.Generator) -> ObjectSpec:
        """The task's object: the chosen one, or a random catalogue entry."""
        if self.obj is not None:
            return self.obj
        names = catalogue_names()
        return resolve_object(names[int(rng.integers(len(names)))])

    def point_in(
        self, module: int, margin_m: float, rng: np.random.Generator
    ) -> tuple[float, float]:
        """A uniform point of ``module`` at least ``margin_m`` from its edges."""
        cx, cy = self.layout.module_center(module)
        half = self.layout.pitch_m / 2 - margin_m
        dx, dy = rng.uniform(-half, half, size=2)
        return (float(cx + dx), float(cy + dy))

    def sample(
        self, rng: np.random.Generator
    ) -> tuple[ObjectSpec, tuple[float, float], tuple[float, float]]:
        """(object, start, target) of a new task."""
        spec = self.object_for(rng)
        n = self.layout.n_modules
        start = self.point_in(int(rng.integers(n)), self.start_margin_m, rng)
        start_module = self.layout.module_of(*start)
        for _ in range(100):
            module = start_module if self.target_in_start_module else int(rng.integers(n))
            target = self.point_in(module, self.target_margin_m, rng)
            if math.dist(start, target) > self.min_distance_m:
                return spec, start, target
        raise ConfigError(  # pragma: no cover - needs margins that leave no room
            f"no target more than {self.min_distance_m:g} m from the start in 100 draws"
        )


def resolve_task_object(obj: str | ObjectSpec | None) -> ObjectSpec | None:
    """An environment's ``obj`` argument as a spec (None or ``"random"``: None, a random
    catalogue object per task)."""
    if obj is None or isinstance(obj, ObjectSpec):
        return obj
    if obj.strip().lower() == "random":
        return None
    return resolve_object(obj)


def check_point(layout: Layout, point: object, what: str) -> tuple[float, float]:
    """A task option's (x, y), checked to lie in the workspace."""
    try:
        x, y = (float(v) for v in point)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ConfigError(f"{what} must be (x, y) in metres, got {point!r}") from None
    if layout.module_at(x, y) is None:
        raise ConfigError(
            f"{what} ({x:g}, {y:g}) m is outside the {layout.grid} workspace "
            f"(x in ±{layout.width_m / 2:g}, y in ±{layout.height_m / 2:g})"
        )
    return (x, y)


def sample_many(
    sampler: TaskSampler, specs: tuple[ObjectSpec, ...], rng: np.random.Generator
) -> tuple[tuple[tuple[float, float], tuple[float, float]], ...]:
    """(start, target) for each of ``specs``: starts in distinct modules, targets in
    distinct modules (each object's own start module with ``target_in_start_module``), the
    starts not overlapping (drawn again until they do not)."""
    layout = sampler.layout
    n = len(specs)
    if n > layout.n_modules:
        raise ConfigError(
            f"{n} objects on a {layout.grid} grid: at most one per module ({layout.n_modules})"
        )
    for _ in range(100):
        start_modules = rng.permutation(layout.n_modules)[:n]
        starts = [sampler.point_in(int(m), sampler.start_margin_m, rng) for m in start_modules]
        if _overlap(specs, starts):
            continue
        if sampler.target_in_start_module:
            target_modules = start_modules
        else:
            target_modules = rng.permutation(layout.n_modules)[:n]
        targets = [sampler.point_in(int(m), sampler.target_margin_m, rng) for m in target_modules]
        if all(
            math.dist(s, t) > sampler.min_distance_m for s, t in zip(starts, targets, strict=True)
        ):
            return tuple(zip(starts, targets, strict=True))
    raise ConfigError(  # pragma: no cover - needs objects that cannot be placed
        f"could not place {n} objects without overlap in 100 draws"
    )


def _overlap(specs: tuple[ObjectSpec, ...], points: list[tuple[float, float]]) -> bool:
    for i in range(len(specs)):
        for j in range(i + 1, len(specs)):
            gap = math.dist(points[i], points[j])
            if gap < specs[i].footprint_radius_m + specs[j].footprint_radius_m + 0.01:
                return True
    return False

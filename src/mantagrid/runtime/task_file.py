"""Task files: the one format ``mantagrid plan`` and ``mantagrid run`` read.

A JSON list, one entry per object::

    [{"object": "sphere", "start": [-0.5, 0.5], "target": [0.5, -0.5]},
     {"object": "sphere:radius=0.03", "name": "big", "start": [0.5, 0.5], "target": [0, 0]},
     {"object": "cube", "start": [0.0, 0.0], "parked": true}]

- ``object``: a catalogue name or an object spec (``mantagrid objects``) that fits in one
  module (:func:`~mantagrid.platform.base.check_fits`);
- ``name`` (optional): the object's name in plans, logs and results; by default the object's
  own name, and repeated objects are numbered ``-2``, ``-3`` ...; names must be unique;
- ``start``, ``target``: ``[x, y]`` in metres, inside the workspace;
- ``parked`` (optional, default false): the object stays where it is and blocks its module;
  it may leave out ``target``, and a target other than its start is refused;
- ``timeout_s`` (optional): this object's own time limit in seconds (a long route needs
  more than a short one); by default the run config's.

Every error names the entry (its index and name) and the key.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydantic import Field, field_validator

from mantagrid.configuration import ConfigModel, read_json, validate
from mantagrid.errors import ConfigError, MantagridError, PlanRequestError
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec, resolve_object, with_name
from mantagrid.planning import PlanTask
from mantagrid.platform.base import check_fits
from mantagrid.runtime.parallel import ObjectTask

Point = tuple[float, float]


class TaskEntry(ConfigModel):
    """One entry of a task file."""

    object: str = Field(min_length=1, description="catalogue name or object spec")
    name: str | None = Field(None, min_length=1, description="default: the object's name")
    start: Point
    target: Point | None = None
    parked: bool = False
    timeout_s: float | None = Field(None, gt=0.0, description="default: the run config's")

    @field_validator("start", "target", mode="before")
    @classmethod
    def _point(cls, value: Any) -> Any:
        if value is None:
            return value
        if (
            not isinstance(value, (list, tuple))
            or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
            or not all(_finite(v) for v in value)
        ):
            raise ValueError(f"must be [x, y] in metres, finite numbers, got {_short(value)}")
        return value


def _finite(value: float) -> bool:
    """Whether ``value`` is a finite float (an integer too large for a float is not)."""
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _entry_label(index: int, raw: Any) -> str:
    named = raw.get("name") or raw.get("object") if isinstance(raw, dict) else None
    return f"entry {index}" + (f" ({named!r})" if isinstance(named, str) else "")


def _task(entry: TaskEntry, spec: ObjectSpec, layout: Layout, where: str) -> ObjectTask:
    if entry.target is None and not entry.parked:
        raise ConfigError(f"{where}: target is missing (only a parked object may leave it out)")
    target = entry.start if entry.target is None else entry.target
    for key, (x, y) in (("start", entry.start), ("target", target)):
        if layout.module_at(x, y) is None:
            raise PlanRequestError(
                f"{where}: {key} ({x:g}, {y:g}) is outside the {layout.grid} workspace"
            )
    first, last = layout.module_of(*entry.start), layout.module_of(*target)
    if entry.parked and first != last:
        raise PlanRequestError(
            f"{where}: parked object starts in M{first} but its target is in M{last}; "
            "a parked object does not move"
        )
    if entry.parked and target != entry.start:
        (x, y), (tx, ty) = entry.start, target
        raise PlanRequestError(
            f"{where}: parked object starts at ({x:g}, {y:g}) but its target is "
            f"({tx:g}, {ty:g}); a parked object does not move (leave out target)"
        )
    return ObjectTask(spec, entry.start, target, entry.parked, entry.timeout_s)


def parse_tasks(data: Any, layout: Layout, source: str = "tasks") -> list[ObjectTask]:
    """Validate a decoded task list against ``layout``; errors name the entry and key."""
    if not isinstance(data, list) or not data:
        raise ConfigError(f"{source}: expected a non-empty JSON list of tasks")
    tasks: list[ObjectTask] = []
    used: dict[str, int] = {}
    for index, raw in enumerate(data):
        where = f"{source}, {_entry_label(index, raw)}"
        entry = validate(TaskEntry, raw, where)
        try:
            spec = resolve_object(entry.object)
            check_fits(spec, layout)
        except MantagridError as err:
            raise ConfigError(f"{where}: object: {err}") from None
        name = entry.name
        if name is None:
            used[spec.name] = used.get(spec.name, 0) + 1
            count = used[spec.name]
            name = spec.name if count == 1 else f"{spec.name}-{count}"
        try:
            named = with_name(spec, name)
        except MantagridError as err:
            raise ConfigError(f"{where}: name: {err}") from None
        tasks.append(_task(entry, named, layout, where))
    names = [t.name for t in tasks]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ConfigError(f"{source}: object names repeat: {', '.join(repeated)} (give a name)")
    return tasks


def load_tasks(path: str | Path, layout: Layout) -> list[ObjectTask]:
    """Read and validate a task file."""
    return parse_tasks(read_json(path, "tasks file"), layout, f"tasks file {path}")


def plan_tasks(tasks: Sequence[ObjectTask], layout: Layout) -> list[PlanTask]:
    """The planner's view of the tasks: each object's start and target module."""
    return [
        PlanTask(t.name, layout.module_of(*t.start), layout.module_of(*t.target), parked=t.parked)
        for t in tasks
    ]

"""A run's :class:`SceneSetup` from its ``config.yaml``, its events and its trajectory.

The run folders differ in where they keep things:

- ``demo`` / ``reach`` (``job: reach``): ``platform`` (the backend's ``describe()``: grid,
  pitch, limits with the rest height), ``object``, ``target``;
- ``run`` (``job: multi-object run``): ``platform`` and ``tasks`` (object, target, parked);
- an experiment trial (``experiments/episodes.py``): ``grid``, ``backend``, ``object``,
  ``targets`` (legs in turn; the last is the target drawn); no pitch or rest height, so the
  defaults.

Routes: a reach program's ``route`` event holds the whole route (its first is drawn; a
replan is an event on the timeline), a multi-object run's ``plan step`` events one hop each
(chained). An object in the trajectory that the config does not describe is drawn as a
small sphere, and a note says so.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from mantagrid.errors import GridSpecError, LayoutError, ObjectSpecError, RunFolderError
from mantagrid.events import Event
from mantagrid.layout import DEFAULT_PITCH_M, Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import DEFAULT_REST_HEIGHT_M
from mantagrid.recording.trajectory import actuator_count, object_names
from mantagrid.viewer.frames import SceneSetup

STAND_IN_RADIUS_M = 0.02


def scene_setup(
    config: Mapping[str, Any], events: Sequence[Event], table: Any
) -> tuple[SceneSetup, list[str]]:
    """The setup of a run and the notes on what had to be guessed."""
    notes: list[str] = []
    layout, rest, backend = _platform(config)
    n = actuator_count(table)
    if n != layout.n_actuators:
        raise RunFolderError(
            f"config.yaml describes a {layout.grid} grid ({layout.n_actuators} actuators) but "
            f"the trajectory has {n} actuator columns"
        )
    specs, targets = _objects(config)
    objects = []
    for name in object_names(table):
        spec = specs.get(name)
        if spec is None:
            spec = ObjectSpec(name, "sphere", (STAND_IN_RADIUS_M,), 0.03)
            notes.append(f"object {name!r} is not described in config.yaml: drawn as a sphere")
        objects.append(spec)
    names = [o.name for o in objects]
    setup = SceneSetup(
        layout=layout,
        rest_height_m=rest,
        objects=tuple(objects),
        backend=backend,
        targets={k: v for k, v in targets.items() if k in names},
        routes=_routes(events, names),
    )
    return setup, notes


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RunFolderError(f"config.yaml: {what} must be a number, got {value!r}")
    return float(value)


def _platform(config: Mapping[str, Any]) -> tuple[Layout, float, str]:
    platform = config.get("platform")
    try:
        if isinstance(platform, Mapping):
            pitch = _number(platform.get("pitch_m", DEFAULT_PITCH_M), "platform.pitch_m")
            limits = platform.get("limits")
            rest = DEFAULT_REST_HEIGHT_M
            if isinstance(limits, Mapping) and "rest_height_m" in limits:
                rest = _number(limits["rest_height_m"], "platform.limits.rest_height_m")
            layout = Layout.from_grid(str(platform.get("grid", "")), pitch)
            return layout, rest, str(platform.get("backend", "unknown"))
        if "grid" in config:
            layout = Layout.from_grid(str(config["grid"]))
            return layout, DEFAULT_REST_HEIGHT_M, str(config.get("backend", "unknown"))
    except (GridSpecError, LayoutError) as err:
        raise RunFolderError(f"config.yaml: {err}") from None
    raise RunFolderError("config.yaml names no grid (neither platform.grid nor grid)")


def _spec(values: Any, where: str) -> ObjectSpec:
    if not isinstance(values, Mapping):
        raise RunFolderError(f"config.yaml: {where} is not a mapping")
    try:
        f = [float(v) for v in values.get("friction", (0.5, 0.005, 0.0001))]
        if len(f) != 3:
            raise ValueError(f"friction needs three numbers, got {len(f)}")
        return ObjectSpec(
            name=str(values["name"]),
            shape=str(values["shape"]),
            size=tuple(float(v) for v in values["size_m"]),
            mass_kg=float(values["mass_kg"]),
            lying=bool(values.get("lying", False)),
            friction=(f[0], f[1], f[2]),
            description=str(values.get("description", "")),
        )
    except (KeyError, TypeError, ValueError, ObjectSpecError) as err:
        raise RunFolderError(f"config.yaml: {where}: bad object ({err})") from None


def _point(value: Any, where: str) -> tuple[float, float]:
    if not (isinstance(value, Sequence) and len(value) == 2):
        raise RunFolderError(f"config.yaml: {where} must be [x, y], got {value!r}")
    return (_number(value[0], where), _number(value[1], where))


def _objects(
    config: Mapping[str, Any],
) -> tuple[dict[str, ObjectSpec], dict[str, tuple[float, float]]]:
    specs: dict[str, ObjectSpec] = {}
    targets: dict[str, tuple[float, float]] = {}
    if "object" in config:
        spec = _spec(config["object"], "object")
        specs[spec.name] = spec
        if "target" in config:
            targets[spec.name] = _point(config["target"], "target")
        elif isinstance(config.get("targets"), Sequence) and config["targets"]:
            targets[spec.name] = _point(config["targets"][-1], "targets")
    tasks = config.get("tasks")
    if isinstance(tasks, Sequence):
        for i, task in enumerate(tasks):
            if not isinstance(task, Mapping):
                raise RunFolderError(f"config.yaml: tasks[{i}] is not a mapping")
            spec = _spec(task.get("object"), f"tasks[{i}].object")
            specs[spec.name] = spec
            if not task.get("parked", False) and "target" in task:
                targets[spec.name] = _point(task["target"], f"tasks[{i}].target")
    return specs, targets


def _routes(events: Sequence[Event], names: Sequence[str]) -> dict[str, tuple[int, ...]]:
    """Each object's planned module path from the ``route`` events."""
    routes: dict[str, list[int]] = {}
    whole: set[str] = set()
    for event in events:
        if event.kind != "route":
            continue
        modules = event.data.get("modules")
        if not isinstance(modules, list) or not all(isinstance(m, int) for m in modules):
            continue
        name = event.data.get("object")
        if not isinstance(name, str):
            if len(names) != 1:
                continue
            name = names[0]
        path = routes.setdefault(name, [])
        if "plan step" in event.message:
            if path and path[-1] == modules[0]:
                path.extend(modules[1:])
            elif not path:
                path.extend(modules)
        elif name not in whole:
            whole.add(name)
            routes[name] = list(modules)
    return {name: tuple(path) for name, path in routes.items() if path}

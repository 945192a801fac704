"""Task files for multi-object runs: a JSON list of objects with start and target points.

Each entry: ``{"object": NAME|SPEC, "start": [x, y], "target": [x, y]}``, optionally
``"name"`` (default: the object's name; repeated objects get ``-2``, ``-3`` ...) and
``"parked": true`` (the object stays where it is; ``target`` may be left out).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from mantagrid.errors import ConfigError, MantagridError
from mantagrid.layout import Layout
from mantagrid.objects import resolve_object, with_name
from mantagrid.runtime.parallel import ObjectTask


def _point(entry: dict[str, Any], key: str, where: str) -> tuple[float, float]:
    value = entry.get(key)
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        or not all(math.isfinite(float(v)) for v in value)
    ):
        raise ConfigError(f"{where}: {key!r} must be [x, y] in metres, got {value!r}")
    return (float(value[0]), float(value[1]))


def parse_tasks(data: Any, layout: Layout, source: str = "tasks") -> list[ObjectTask]:
    """Validate a decoded task list against ``layout``; errors name the entry."""
    if not isinstance(data, list) or not data:
        raise ConfigError(f"{source}: expected a non-empty JSON list of tasks")
    tasks: list[ObjectTask] = []
    used: dict[str, int] = {}
    for index, entry in enumerate(data):
        where = f"{source}: task {index}"
        if not isinstance(entry, dict):
            raise ConfigError(f"{where}: expected an object with object/start/target")
        unknown = sorted(set(entry) - {"object", "name", "start", "target", "parked"})
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)}")
        if not isinstance(entry.get("object"), str):
            raise ConfigError(f"{where}: 'object' must be a catalogue name or object spec")
        try:
            spec = resolve_object(entry["object"])
        except MantagridError as err:
            raise ConfigError(f"{where}: {err}") from None
        parked = entry.get("parked", False)
        if not isinstance(parked, bool):
            raise ConfigError(f"{where}: 'parked' must be true or false")
        start = _point(entry, "start", where)
        target = start if parked and "target" not in entry else _point(entry, "target", where)
        for key, (x, y) in (("start", start), ("target", target)):
            if layout.module_at(x, y) is None:
                raise ConfigError(
                    f"{where}: {key} ({x:g}, {y:g}) is outside the {layout.grid} workspace"
                )
        name = entry.get("name")
        if name is None:
            count = used.get(spec.name, 0) + 1
            used[spec.name] = count
            name = spec.name if count == 1 else f"{spec.name}-{count}"
        if not isinstance(name, str) or not name:
            raise ConfigError(f"{where}: 'name' must be a non-empty string")
        tasks.append(ObjectTask(with_name(spec, name), start, target, parked))
    names = [t.name for t in tasks]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ConfigError(f"{source}: object names repeat: {', '.join(repeated)}")
    return tasks


def load_tasks(path: Path, layout: Layout) -> list[ObjectTask]:
    """Read and validate a task file."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as err:
        raise ConfigError(f"cannot read task file {path}: {err.strerror}") from None
    except json.JSONDecodeError as err:
        raise ConfigError(f"task file {path} is not valid JSON: {err}") from None
    return parse_tasks(data, layout, str(path))

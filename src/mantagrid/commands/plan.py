"""``mantagrid plan``: plan several objects' module routes under a separation policy.

The tasks file is a JSON list of ``{"object": NAME, "start": [x, y], "target": [x, y]}``
(metres, platform frame) with an optional ``"parked": true`` (then ``target`` may be left
out; a parked object never moves and blocks its module). Points are mapped to modules with
:meth:`~mantagrid.layout.Layout.module_of`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from mantagrid.commands.common import GridOption, JsonOption, PitchOption, print_json
from mantagrid.errors import ConfigError, PlanRequestError, PointOutsideError

if TYPE_CHECKING:
    from mantagrid.layout import Layout
    from mantagrid.planning import Plan, PlanTask

_KEYS = {"object", "start", "target", "parked"}


def register(app: typer.Typer) -> None:
    """Add ``plan`` to the top-level app."""
    app.command("plan")(plan_command)


def plan_command(
    tasks: Annotated[
        Path,
        typer.Option(
            "--tasks",
            help='JSON list of {"object": NAME, "start": XY, "target": XY} with XY a '
            'two-number list (x, y in metres); optional "parked": true',
        ),
    ],
    grid: GridOption = "2x2",
    pitch: PitchOption = 0.5,
    policy: Annotated[
        str, typer.Option("--policy", help="same-module | edge-adjacent | diagonal")
    ] = "same-module",
    follow: Annotated[
        bool,
        typer.Option("--follow", help="allow moving into a module in the step its occupant leaves"),
    ] = False,
    separate_passive: Annotated[
        bool,
        typer.Option(
            "--separate-passive",
            help="keep the policy's distance to finished and parked objects too",
        ),
    ] = False,
    as_json: JsonOption = False,
) -> None:
    """Plan conflict-free module sequences for several objects (one step = one pass)."""
    from mantagrid.layout import Layout
    from mantagrid.planning import SeparationPolicy, plan

    lay = Layout.from_grid(grid, pitch_m=pitch)
    kind = SeparationPolicy.parse(policy).kind
    pol = SeparationPolicy(kind, follow=follow, separate_passive=separate_passive)
    result = plan(lay, load_tasks(tasks, lay), pol)
    if as_json:
        print_json(result.to_dict())
    else:
        _print_table(result)


def load_tasks(path: Path, layout: Layout) -> list[PlanTask]:
    """Read a tasks file; :class:`ConfigError` naming the entry for anything malformed."""
    from mantagrid.planning import PlanTask

    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"cannot read tasks file {path}: {err.strerror or err}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ConfigError(
            f"tasks file {path} is not valid JSON: {err.msg} (line {err.lineno}, "
            f"column {err.colno})"
        ) from None
    if not isinstance(data, list):
        raise ConfigError(f"tasks file {path}: expected a JSON list of objects, got {_kind(data)}")
    out: list[PlanTask] = []
    for index, entry in enumerate(data):
        where = f"tasks file {path}, entry {index}"
        if not isinstance(entry, dict):
            raise ConfigError(f"{where}: expected an object {{...}}, got {_kind(entry)}")
        name = entry.get("object")
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(f'{where}: "object" must be a non-empty name, got {name!r}')
        where = f"{where} ({name!r})"
        unknown = sorted(set(entry) - _KEYS)
        if unknown:
            raise ConfigError(
                f"{where}: unknown key(s) {', '.join(unknown)}; allowed: object, start, "
                "target, parked"
            )
        parked = entry.get("parked", False)
        if not isinstance(parked, bool):
            raise ConfigError(f'{where}: "parked" must be true or false, got {parked!r}')
        if "start" not in entry:
            raise ConfigError(f'{where}: "start" is missing')
        if "target" not in entry and not parked:
            raise ConfigError(f'{where}: "target" is missing (only a parked object may omit it)')
        start = _module(layout, entry["start"], where, name, "start")
        target = (
            start
            if "target" not in entry
            else _module(layout, entry["target"], where, name, "target")
        )
        if parked and target != start:
            raise PlanRequestError(
                f"{where}: parked object starts in M{start} but its target is in M{target}; "
                "a parked object does not move"
            )
        out.append(PlanTask(name, start, target, parked=parked))
    return out


def _kind(value: Any) -> str:
    return type(value).__name__ if value is not None else "null"


def _module(layout: Layout, value: Any, where: str, name: str, what: str) -> int:
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        or not all(math.isfinite(v) for v in value)
    ):
        raise ConfigError(f'{where}: "{what}" must be [x, y] in metres, got {value!r}')
    x, y = float(value[0]), float(value[1])
    try:
        return layout.module_of(x, y)
    except PointOutsideError as err:
        raise PlanRequestError(f"object {name!r}: {what} is outside the grid: {err}") from None


def _print_table(result: Plan) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    table = Table("object", "start", "target", "arrives", f"modules at steps 0..{result.makespan}")
    for task in result.tasks:
        arrives = "parked" if task.parked else f"t={result.costs[task.name]}"
        table.add_row(
            task.name,
            f"M{task.start}",
            f"M{task.target}",
            arrives,
            " ".join(f"M{m}" for m in result.paths[task.name]),
        )
    console.print(table)
    console.print(
        f"makespan {result.makespan} steps, sum of costs {result.sum_of_costs} "
        f"(Manhattan bound {result.lower_bound})"
    )
    console.print(f"policy {result.policy.describe()}, found by {result.method}")

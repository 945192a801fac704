"""``mantagrid plan``: plan several objects' module routes under a separation policy.

The tasks file is the one ``mantagrid run`` reads (:mod:`mantagrid.runtime.task_file`);
points are mapped to modules with :meth:`~mantagrid.layout.Layout.module_of`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from mantagrid.commands.common import GridOption, JsonOption, PitchOption, print_json

if TYPE_CHECKING:
    from mantagrid.planning import Plan

_KEYS = {"object", "start", "target", "parked"}


def register(app: typer.Typer) -> None:
    """Add ``plan`` to the top-level app."""
    app.command("plan")(plan_command)


def plan_command(
    tasks: Annotated[
        Path,
        typer.Option(
            "--tasks",
            help='JSON list of {"object": NAME|SPEC, "start": XY, "target": XY} with XY a '
            'two-number list (x, y in metres); optional "name" and "parked": true',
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
    from mantagrid.runtime.task_file import load_tasks, plan_tasks

    lay = Layout.from_grid(grid, pitch_m=pitch)
    kind = SeparationPolicy.parse(policy).kind
    pol = SeparationPolicy(kind, follow=follow, separate_passive=separate_passive)
    result = plan(lay, plan_tasks(load_tasks(tasks, lay), lay), pol)
    if as_json:
        print_json(result.to_dict())
    else:
        _print_table(result)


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

"""The ``mantagrid`` command.

Every error mantagrid raises on purpose is printed as one line (``error: ...``) with exit
status 2; nothing prints a traceback for bad input. Ctrl-C, SIGTERM and SIGHUP stop a
command the same way (:mod:`mantagrid.interrupts`): run folders are closed as
``interrupted: <signal>`` with everything recorded so far, and the exit status is
128 + the signal number.
"""

from __future__ import annotations

import signal
import sys
from typing import Annotated

import typer

from mantagrid.commands import register_all
from mantagrid.commands.common import (
    GridOption,
    JsonOption,
    PitchOption,
    parse_point,
    print_json,
)
from mantagrid.errors import MantagridError
from mantagrid.interrupts import (
    exit_status,
    received_signal,
    signal_name,
    signal_of,
    stop_on_signals,
)

app = typer.Typer(
    name="mantagrid",
    help="Modular soft manipulation surfaces: simulation, control, planning, hardware.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.command()
def layout(
    grid: GridOption = "2x2",
    pitch: PitchOption = 0.5,
    point: Annotated[
        str | None, typer.Option("--point", help="X,Y in metres: print the module holding it")
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Print the actuators and modules of a grid (the paper's numbering, row-major)."""
    from mantagrid.layout import Layout

    lay = Layout.from_grid(grid, pitch_m=pitch)
    if point is not None:
        x, y = parse_point(point)
        module = lay.module_of(x, y)
        if as_json:
            print_json({"x": x, "y": y, "module": module})
        else:
            typer.echo(f"M{module}")
        return
    if as_json:
        print_json(lay.to_dict())
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(
        f"[bold]{lay.grid}[/bold] grid, pitch {lay.pitch_m:g} m: {lay.n_actuators} actuators, "
        f"{lay.n_modules} modules, workspace {lay.width_m:g} x {lay.height_m:g} m "
        "(origin at the centre, +x right, +y up)"
    )
    table = Table("module", "actuators", "centre x, y (m)", "edge neighbours", "diagonal")
    for m in range(lay.n_modules):
        cx, cy = lay.module_center(m)
        table.add_row(
            f"M{m}",
            " ".join(f"A{a}" for a in lay.actuators_of(m)),
            f"{cx:+.3f}, {cy:+.3f}",
            " ".join(f"M{n}" for n in lay.edge_neighbours(m)),
            " ".join(f"M{n}" for n in lay.diagonal_neighbours(m)),
        )
    console.print(table)


@app.command()
def objects(as_json: JsonOption = False) -> None:
    """List the object catalogue (the paper's Table I)."""
    from mantagrid.objects import CATALOGUE

    if as_json:
        print_json([spec.to_dict() for spec in CATALOGUE.values()])
        return
    from rich.console import Console
    from rich.table import Table

    table = Table("name", "shape", "mass (g)", "size", "friction", "description")
    for spec in CATALOGUE.values():
        table.add_row(
            spec.name,
            spec.shape,
            f"{spec.mass_kg * 1000:g}",
            spec.describe_size(),
            f"{spec.friction[0]:g}",
            spec.description,
        )
    Console().print(table)
    typer.echo(
        "Custom objects: NAME:key=value,... e.g. sphere:radius=0.03,mass=0.06, "
        "box:size=0.05,mass_g=40, cylinder:radius=0.02,height=0.1,mass=0.05,lying=true, "
        "or a YAML file."
    )


register_all(app)


TYPER_INTERRUPT_STATUS = 130
"""The status Typer exits with when a ``KeyboardInterrupt`` ends a command."""


def main() -> None:
    """Console entry point: one-line errors, no tracebacks for bad input; signals stop the
    command as Ctrl-C does and exit with 128 + the signal number."""
    with stop_on_signals():
        try:
            app()  # standalone: usage errors print their own message and exit
        except MantagridError as err:
            typer.echo(f"error: {err}", err=True)
            sys.exit(2)
        except KeyboardInterrupt as exc:  # stopped outside a command's body
            typer.echo(f"interrupted by {signal_name(signal_of(exc))}", err=True)
            sys.exit(exit_status(exc))
        except SystemExit as done:
            if done.code != TYPER_INTERRUPT_STATUS:
                raise
            # Typer turns any KeyboardInterrupt into status 130; say which signal it was
            signum = received_signal() or int(signal.SIGINT)
            typer.echo(f"interrupted by {signal_name(signum)}", err=True)
            sys.exit(128 + signum)


if __name__ == "__main__":
    main()

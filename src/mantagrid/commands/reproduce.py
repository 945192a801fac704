"""``mantagrid reproduce``: every experiment of the paper, resumable, and one report that
checks the paper's claims (``report.md``, ``report.html``; ``docs/reproduce.md``)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mantagrid.commands.common import (
    AddressOption,
    ExecutorOption,
    FabricConfigOption,
    SheetOption,
)
from mantagrid.experiments.options import DEFAULT_FABRIC

BACKENDS = ("fabric", "surface")
SHEETS = ("draped", "taut")


def register(app: typer.Typer) -> None:
    @app.command()
    def reproduce(
        quick: Annotated[
            bool,
            typer.Option("--quick", help="a subset of every experiment (under 15 min, 2 cores)"),
        ] = False,
        backend: Annotated[
            str, typer.Option("--backend", help="fabric (the MuJoCo fabric, default) or surface")
        ] = "fabric",
        jobs: Annotated[
            int,
            typer.Option(
                "--jobs", help="trials run in parallel (under --executor ray: tasks in flight)"
            ),
        ] = 1,
        executor: ExecutorOption = "local",
        address: AddressOption = None,
        out: Annotated[
            Path | None,
            typer.Option(
                "--out", help="output folder (default runs/reproduce or runs/reproduce-quick)"
            ),
        ] = None,
        fabric: SheetOption = DEFAULT_FABRIC,
        fabric_config: FabricConfigOption = None,
        part: Annotated[
            list[str] | None,
            typer.Option("--part", help="only this part (repeatable; e.g. passing-timed)"),
        ] = None,
        no_progress: Annotated[bool, typer.Option("--no-progress")] = False,
    ) -> None:
        """Run the paper's experiments (resumable) and report its claims, claim by claim."""
        from mantagrid.commands.common import check_executor
        from mantagrid.errors import ConfigError
        from mantagrid.outputs import check_output_folder
        from mantagrid.reproduce.plan import RunSettings, plan
        from mantagrid.reproduce.report import summary_line
        from mantagrid.reproduce.run import reproduce as run_reproduction

        if backend not in BACKENDS:
            raise ConfigError(f"--backend: reproduce runs on fabric or surface, not {backend!r}")
        if fabric not in SHEETS:
            raise ConfigError(f"--fabric: the sheet is taut or draped, not {fabric!r}")
        if not 1 <= jobs <= 256:
            raise ConfigError(f"--jobs: give 1 to 256 parallel trials, not {jobs}")
        where = check_executor(executor, address)
        folder = out or Path("runs") / ("reproduce-quick" if quick else "reproduce")
        check_output_folder(folder, "--out")
        settings = RunSettings(
            out_dir=folder,
            quick=quick,
            jobs=jobs,
            backend=backend,
            fabric=fabric,
            fabric_config=fabric_config,
            show_progress=not no_progress,
            parts=tuple(part or ()),
            executor=where.kind,
            address=where.address,
        )
        for planned in plan(settings):  # a bad part or fabric config fails here, before work
            planned.experiment.trials(planned.options)
        done = run_reproduction(settings, say=typer.echo)
        typer.echo(f"wrote {done.files.markdown}")
        typer.echo(f"wrote {done.files.html}")
        typer.echo(summary_line(done.results))

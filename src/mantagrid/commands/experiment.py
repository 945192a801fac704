"""``mantagrid experiment NAME``: run one of the paper's experiments and print its table."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from mantagrid.commands.common import AddressOption, ExecutorOption


def register(app: typer.Typer) -> None:
    @app.command()
    def experiment(
        name: Annotated[str, typer.Argument(help="passing, directional, target-reaching, ...")],
        quick: Annotated[
            bool, typer.Option("--quick", help="a small subset that runs in minutes")
        ] = False,
        grid: Annotated[str | None, typer.Option("--grid", help="only this grid (RxC)")] = None,
        mode: Annotated[
            str | None, typer.Option("--mode", help="only this passing mode (timed, closed-loop)")
        ] = None,
        out: Annotated[
            Path | None, typer.Option("--out", help="output folder (default runs/experiments/NAME)")
        ] = None,
        jobs: Annotated[
            int,
            typer.Option(
                "--jobs", help="trials run in parallel (under --executor ray: tasks in flight)"
            ),
        ] = 1,
        executor: ExecutorOption = "local",
        address: AddressOption = None,
        backend: Annotated[
            str,
            typer.Option(
                "--backend",
                help="fabric (the MuJoCo fabric, default) or surface (the fast reduced-order "
                "surface); rows of other backends are kept apart by their key",
            ),
        ] = "fabric",
        fabric: Annotated[
            str,
            typer.Option(
                "--fabric", help="the fabric backend's sheet: taut (default) or draped (paper's)"
            ),
        ] = "taut",
        fabric_config: Annotated[
            Path | None,
            typer.Option(
                "--fabric-config", help="a fabric config YAML (e.g. a calibration) to run on"
            ),
        ] = None,
        repeats: Annotated[
            int | None, typer.Option("--repeats", help="at most this many seeds per trial")
        ] = None,
        no_progress: Annotated[bool, typer.Option("--no-progress")] = False,
    ) -> None:
        """Run an experiment: trials (resumable), tables (markdown + CSV), figures."""
        from mantagrid.commands.common import check_executor
        from mantagrid.errors import ConfigError
        from mantagrid.experiments.options import BACKENDS
        from mantagrid.outputs import check_output_folder

        if backend not in BACKENDS:
            raise ConfigError(f"experiments run on the fabric or surface backend, not {backend!r}")
        where = check_executor(executor, address)
        folder = out or Path("runs/experiments") / (name + ("-quick" if quick else ""))
        check_output_folder(folder, "--out")
        run_and_print(
            name,
            quick=quick,
            grid=grid,
            out_dir=folder,
            jobs=jobs,
            show_progress=not no_progress,
            mode=mode,
            backend=backend,
            fabric=fabric,
            fabric_config=fabric_config,
            repeats=repeats,
            executor=where.kind,
            address=where.address,
        )


def run_and_print(name: str, **options: Any) -> None:
    """Run the experiment ``name`` with ``options`` (validated) and print its report."""
    from mantagrid.configuration import validate
    from mantagrid.experiments import get_experiment
    from mantagrid.experiments.options import ExperimentOptions
    from mantagrid.experiments.runner import run_experiment

    experiment = get_experiment(name)
    report = run_experiment(experiment, validate(ExperimentOptions, options, "experiment options"))
    typer.echo(report.table_markdown)
    if report.comparison:
        typer.echo("")
        typer.echo(report.comparison)
    typer.echo("")
    for path in report.files:
        typer.echo(f"wrote {path}")

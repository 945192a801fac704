"""``mantagrid experiment NAME``: run one of the paper's experiments and print its table."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from mantagrid.commands.common import (
    AddressOption,
    ExecutorOption,
    FabricConfigOption,
    SheetOption,
    SheetTuningOption,
)
from mantagrid.commands.view import (
    HostOption,
    PortOption,
    SpeedOption,
    ViewArgs,
    ViewOption,
    watch_trials,
)
from mantagrid.experiments.options import DEFAULT_FABRIC

if TYPE_CHECKING:
    from mantagrid.experiments.options import ExperimentOptions
    from mantagrid.experiments.protocol import Experiment


JobsOption = Annotated[
    int,
    typer.Option("--jobs", help="trials run in parallel (under --executor ray: tasks in flight)"),
]
BackendOption = Annotated[
    str,
    typer.Option(
        "--backend",
        help="fabric (the MuJoCo fabric, default) or surface (the fast reduced-order "
        "surface); rows of other backends are kept apart by their key",
    ),
]
DrawSeedOption = Annotated[
    int | None,
    typer.Option(
        "--draw-seed",
        help="reach-suite: draw the tasks from this seed instead of the suite's own",
    ),
]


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
        jobs: JobsOption = 1,
        executor: ExecutorOption = "local",
        address: AddressOption = None,
        backend: BackendOption = "fabric",
        fabric: SheetOption = DEFAULT_FABRIC,
        fabric_config: FabricConfigOption = None,
        repeats: Annotated[
            int | None, typer.Option("--repeats", help="at most this many seeds per trial")
        ] = None,
        sheet_tuning: SheetTuningOption = False,
        draw_seed: DrawSeedOption = None,
        no_progress: Annotated[bool, typer.Option("--no-progress")] = False,
        trial: Annotated[
            str | None,
            typer.Option("--trial", help="run only this trial (again), e.g. to --view it"),
        ] = None,
        list_trials: Annotated[
            bool, typer.Option("--list-trials", help="print the selected trials' keys")
        ] = False,
        view: ViewOption = False,
        host: HostOption = "127.0.0.1",
        port: PortOption = 8080,
        speed: SpeedOption = "1",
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
        if view and trial is None:
            raise ConfigError("--view shows one trial: give --trial KEY (--list-trials)")
        viewing = ViewArgs.from_options(view, host, port, speed)
        options: dict[str, Any] = dict(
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
            backend_tuning=not sheet_tuning,
            draw_seed=draw_seed,
            executor=where.kind,
            address=where.address,
        )
        _dispatch(name, options, trial=trial, list_trials=list_trials, viewing=viewing)


def _dispatch(
    name: str,
    options: dict[str, Any],
    *,
    trial: str | None,
    list_trials: bool,
    viewing: ViewArgs | None,
) -> None:
    """The sweep, one trial (``--trial``) or the list of trials (``--list-trials``)."""
    if list_trials:
        list_and_print(name, **options)
    elif trial is not None:
        run_trial_and_print(name, trial, viewing, **options)
    else:
        run_and_print(name, **options)


def _experiment_and_options(
    name: str, options: dict[str, Any]
) -> tuple[Experiment, ExperimentOptions]:
    from mantagrid.configuration import validate
    from mantagrid.experiments import get_experiment
    from mantagrid.experiments.options import ExperimentOptions

    return get_experiment(name), validate(ExperimentOptions, options, "experiment options")


def list_and_print(name: str, **options: Any) -> None:
    """Print the keys of the trials ``options`` select, one per line."""
    from mantagrid.experiments.single import trial_keys

    experiment, validated = _experiment_and_options(name, options)
    for key in trial_keys(experiment, validated):
        typer.echo(key)


def run_trial_and_print(name: str, key: str, viewing: ViewArgs | None, **options: Any) -> None:
    """Run the one trial ``key`` (shown in the browser with ``viewing``); print its row."""
    from mantagrid.experiments.runner import row_path
    from mantagrid.experiments.single import run_single_trial, select_trial

    experiment, validated = _experiment_and_options(name, options)
    select_trial(experiment, validated, key)  # an unknown key fails before any work
    with watch_trials(viewing):
        run_single_trial(experiment, validated, key)
    path = row_path(validated.out_dir, key)
    typer.echo(path.read_text())
    typer.echo(f"wrote {path}", err=True)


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

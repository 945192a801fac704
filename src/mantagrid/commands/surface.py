"""``mantagrid surface``: the reduced-order surface backend's tools.

- ``mantagrid surface calibrate [--grid 2x2] [--out FILE] [--objects a,b] [--quick]
  [--fabric-config FILE]`` fits the surface model to the fabric simulation (the default
  sheet, or the one of a fabric config; static shapes, then short object paths) and
  writes the parameter file, a figure beside it (``FILE`` with ``.png``) and a summary;
  use the file with ``--backend surface --config FILE``. With ``--jobs N`` or ``--executor
  ray [--address A]`` each object's trajectory fit is a trial on that executor (its rows in
  ``FILE``'s stem + ``-fits/``, resumable); the parameters are those of the one-process fit.
- ``mantagrid surface validate [--quick] [--out DIR] [--jobs N]`` runs the validation suite
  (the same scenarios on both backends; the experiment ``surface-validation``).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from mantagrid.commands.common import (
    AddressOption,
    ExecutorOption,
    FabricConfigOption,
    GridOption,
    JsonOption,
    print_json,
    seed_option,
)
from mantagrid.experiments.options import DEFAULT_FABRIC

if TYPE_CHECKING:
    from mantagrid.calibration.surface import Calibration

DEFAULT_OBJECTS = "sphere,egg,apple,dice,cube,puck,cylinder"


def calibrate(
    grid: GridOption = "2x2",
    out: Annotated[Path, typer.Option("--out", help="parameter file to write (YAML)")] = Path(
        "runs/surface/surface-params.yaml"
    ),
    objects: Annotated[
        str, typer.Option("--objects", help="comma-separated objects whose paths are fitted")
    ] = DEFAULT_OBJECTS,
    quick: Annotated[
        bool, typer.Option("--quick", help="fewer shapes, sphere and puck only (a minute)")
    ] = False,
    seed: Annotated[int, seed_option("seed of the random held-out shapes")] = 0,
    jobs: Annotated[
        int, typer.Option("--jobs", help="objects' fits run in parallel (Ray: tasks in flight)")
    ] = 1,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    fabric_config: FabricConfigOption = None,
    cloth_carry: Annotated[
        bool,
        typer.Option(
            "--cloth-carry",
            help="a draped sheet: also fit the cloth's sideways motion (docs/surface.md), "
            "before the objects' paths",
        ),
    ] = False,
    as_json: JsonOption = False,
) -> None:
    """Fit the surface backend to the fabric simulation and write its parameter file."""
    from contextlib import nullcontext

    from mantagrid.calibration.surface import calibrate as run_calibration
    from mantagrid.calibration.surface_figure import calibration_figure
    from mantagrid.commands.common import check_executor
    from mantagrid.errors import ConfigError
    from mantagrid.experiments.executors import open_executor
    from mantagrid.layout import Layout
    from mantagrid.outputs import check_output_file
    from mantagrid.platform.fabric.config import load_config
    from mantagrid.surface.fit import ShapeSearch
    from mantagrid.surface.params import save_params

    if not 1 <= jobs <= 256:
        raise ConfigError(f"--jobs: give 1 to 256 parallel fits, not {jobs}")
    where = check_executor(executor, address)
    check_output_file(out, "--out")
    check_output_file(out.with_suffix(".png"), "--out (its figure)")
    layout = Layout.from_grid(grid)
    names = _fitted_objects(objects, quick)
    sheet_config = None if fabric_config is None else load_config(fabric_config)
    quick_search = ShapeSearch(stretch_gain=(0.0, 40.0, 90.0), cross_stretch=(0.0, 1.0))

    def progress(message: str) -> None:
        if not as_json:
            typer.echo(message, err=True)

    as_trials = where.kind != "local" or jobs > 1
    with open_executor(where, jobs) if as_trials else nullcontext() as trials_on:
        result = run_calibration(
            grid,
            names,
            seed=seed,
            n_random=1 if quick else 3,
            search=quick_search if quick else None,
            progress=progress,
            executor=trials_on,
            work_dir=out.with_name(out.stem + "-fits") if as_trials else None,
            fabric_config=sheet_config,
            command=_calibrate_command(grid, objects, quick, seed, fabric_config, cloth_carry),
            fit_cloth_carry=cloth_carry,
        )
    path = save_params(result.params, out)
    figure = calibration_figure(result, layout, path.with_suffix(".png"))
    _print_calibration(result, path, figure, as_json)


def _fitted_objects(objects: str, quick: bool) -> list[str]:
    """The objects of ``--objects`` whose paths are fitted (``--quick``: the sphere and the
    puck), each checked to exist: a clear error before minutes of simulation."""
    from mantagrid.objects import resolve_object

    names = [name.strip() for name in objects.split(",") if name.strip()]
    if quick:
        names = [n for n in names if n in ("sphere", "puck")] or names[:1]
    for name in names:
        resolve_object(name)
    return names


def _calibrate_command(
    grid: str,
    objects: str,
    quick: bool,
    seed: int,
    fabric_config: Path | None,
    cloth_carry: bool = False,
) -> str:
    """The command line that makes a parameter file, for its provenance."""
    parts = ["mantagrid surface calibrate", f"--grid {grid}"]
    if objects != DEFAULT_OBJECTS:
        parts.append(f'--objects "{objects}"')
    if quick:
        parts.append("--quick")
    if seed:
        parts.append(f"--seed {seed}")
    if fabric_config is not None:
        parts.append(f"--fabric-config {fabric_config}")
    if cloth_carry:
        parts.append("--cloth-carry")
    return " ".join(parts)


def validate(
    quick: Annotated[bool, typer.Option("--quick", help="a small subset")] = False,
    out: Annotated[Path | None, typer.Option("--out", help="output folder")] = None,
    jobs: Annotated[int, typer.Option("--jobs", help="trials run in parallel")] = 1,
    fabric: Annotated[
        str, typer.Option("--fabric", help="the fabric backend's sheet: draped (default) or taut")
    ] = DEFAULT_FABRIC,
    fabric_config: FabricConfigOption = None,
    surface_config: Annotated[
        Path | None,
        typer.Option(
            "--surface-config",
            help="surface parameter file for the surface side (default: the one shipped for "
            "the sheet)",
        ),
    ] = None,
    no_progress: Annotated[bool, typer.Option("--no-progress")] = False,
) -> None:
    """Run the same scenarios on the fabric and the surface backends and compare them."""
    from mantagrid.commands.experiment import run_and_print
    from mantagrid.outputs import check_output_folder

    name = "surface-validation"
    folder = out or Path("runs/experiments") / (name + ("-quick" if quick else ""))
    check_output_folder(folder, "--out")
    run_and_print(
        name,
        quick=quick,
        out_dir=folder,
        jobs=jobs,
        show_progress=not no_progress,
        fabric=fabric,
        fabric_config=fabric_config,
        surface_config=surface_config,
    )


def _print_calibration(result: Calibration, path: Path, figure: Path, as_json: bool) -> None:
    """The calibration's summary (``--json``) or where its files went."""
    summary = {
        "params_file": str(path),
        "figure": str(figure),
        "shape_rmse_m": result.params.provenance["shape_rmse_m"],
        "shape_rmse_bilinear_only_m": result.params.provenance["shape_rmse_bilinear_only_m"],
        "shape_rmse_held_out_m": result.params.provenance["shape_rmse_held_out_m"],
        "trajectories": [t.to_dict() for t in result.trajectories],
    }
    if as_json:
        print_json(summary)
        return
    typer.echo(f"wrote {path}")
    typer.echo(f"wrote {figure}")
    typer.echo(
        f"use it with: mantagrid reach --backend surface --config {path} ... "
        "(or SurfaceConfig(params_file=...))"
    )


def register(app: typer.Typer) -> None:
    """Add the ``surface`` command group to the top-level app."""
    group = typer.Typer(
        name="surface",
        help="The reduced-order surface backend: calibrate it, validate it against the fabric.",
        no_args_is_help=True,
    )
    group.command("calibrate")(calibrate)
    group.command("validate")(validate)
    app.add_typer(group, name="surface")

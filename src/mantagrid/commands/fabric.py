"""``mantagrid fabric``: the MuJoCo fabric's own tools.

- ``mantagrid fabric calibrate [--out DIR] [--jobs N] [--executor local|ray] [--address A]
  [--sweeps N] [--cells N] [--config FILE] [--quick]`` fits the draped sheet's free
  parameters to the paper's Table II target-reaching rows (no compensation) and writes
  ``fabric-calibration.yaml`` (use it with ``--config FILE`` on the fabric backend, or
  ``mantagrid experiment NAME --fabric-config FILE`` for the held-out experiments) and
  ``calibration.md``; resumable. Its fit rows run on the executor asked for.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mantagrid.commands.common import AddressOption, ExecutorOption


def calibrate(
    out: Annotated[Path, typer.Option("--out", help="output folder")] = Path(
        "runs/fabric-calibration"
    ),
    jobs: Annotated[int, typer.Option("--jobs", help="fit rows run in parallel")] = 1,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    seeds: Annotated[
        int, typer.Option("--seeds", help="placements per fit row (their mean is fitted)")
    ] = 1,
    sweeps: Annotated[
        int, typer.Option("--sweeps", help="passes over the parameters (0: score the start)")
    ] = 1,
    cells: Annotated[
        int | None, typer.Option("--cells", help="cells per module of the simulated sheet")
    ] = None,
    config: Annotated[
        Path | None, typer.Option("--config", help="fabric config YAML to start from")
    ] = None,
    quick: Annotated[
        bool, typer.Option("--quick", help="one parameter, two values (the pipeline only)")
    ] = False,
    no_progress: Annotated[bool, typer.Option("--no-progress")] = False,
) -> None:
    """Fit the draped sheet to the paper's hardware (Table II, target reaching)."""
    from mantagrid.commands.common import check_executor
    from mantagrid.errors import ConfigError

    if jobs < 1 or seeds < 1 or sweeps < 0:
        raise ConfigError("--jobs and --seeds must be at least 1, --sweeps at least 0")
    where = check_executor(executor, address)
    from mantagrid.outputs import check_output_folder

    check_output_folder(out, "--out")
    from mantagrid.calibration.fabric import (
        QUICK_SPACE,
        SPACE,
        calibrate_fabric,
        sheet_for,
        write_calibration,
    )
    from mantagrid.platform.fabric.config import FabricPlatformConfig, load_config

    base = load_config(config) if config is not None else FabricPlatformConfig.draped_uncalibrated()
    if cells is not None:
        base = sheet_for(base, {"cells_per_module": cells})
    parts = ["mantagrid fabric calibrate", f"--sweeps {sweeps}", f"--seeds {seeds}"]
    parts += [f"--cells {cells}"] if cells is not None else []
    parts += [f"--config {config}"] if config is not None else []
    parts += ["--quick"] if quick else []

    def progress(message: str) -> None:
        if not no_progress:
            typer.echo(message, err=True)

    from mantagrid.experiments.executors import open_executor

    with open_executor(where, jobs) as trials_on:
        result = calibrate_fabric(
            out, base, QUICK_SPACE if quick else SPACE, sweeps, jobs, progress, seeds, trials_on
        )
    config_path, report = write_calibration(result, out, " ".join(parts))
    typer.echo(report.read_text())
    typer.echo(f"wrote {config_path}")
    typer.echo(f"wrote {report}")


def register(app: typer.Typer) -> None:
    """Add the ``fabric`` command group to the top-level app."""
    group = typer.Typer(
        name="fabric",
        help="The MuJoCo fabric: fit the draped sheet to the paper's hardware.",
        no_args_is_help=True,
    )
    group.command("calibrate")(calibrate)
    app.add_typer(group, name="fabric")

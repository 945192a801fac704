"""Option types and argument parsers shared by the ``mantagrid`` sub-commands."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from mantagrid.errors import ConfigError
from mantagrid.outputs import check_output_folder

GridOption = Annotated[str, typer.Option("--grid", help="modules as ROWSxCOLS, e.g. 2x2")]
PitchOption = Annotated[float, typer.Option("--pitch", help="actuator spacing in metres")]
JsonOption = Annotated[bool, typer.Option("--json", help="print JSON instead of a table")]


def check_seed(value: int) -> int:
    """A ``--seed`` as given, checked before any work: a seed is a non-negative integer
    (numpy's generators refuse negative seeds)."""
    if value < 0:
        raise ConfigError(f"--seed: {value} is negative; a seed is an integer from 0 up")
    return value


def seed_option(help_text: str = "seed of the run's random numbers") -> Any:
    """The ``--seed`` option of every command (checked by :func:`check_seed`)."""
    return typer.Option("--seed", help=help_text, callback=check_seed)


SeedOption = Annotated[int, seed_option("seed of tracker noise and dither")]


def _check_runs_dir(value: Path) -> Path:
    return check_output_folder(value, "--runs-dir")


RunsOption = Annotated[
    Path,
    typer.Option("--runs-dir", help="where run folders go", callback=_check_runs_dir),
]
"""``--runs-dir``, checked before any work (:func:`mantagrid.outputs.check_output_folder`)."""
FabricOption = Annotated[
    str | None,
    typer.Option(
        "--fabric",
        help="the sheet: draped (the paper's, default) or taut; with --backend surface, the "
        "surface parameters fitted to that sheet",
    ),
]


DeadActuatorsOption = Annotated[
    str | None,
    typer.Option(
        "--dead-actuators",
        help="actuators that no longer move, e.g. A4,A11 (stuck at rest): routes avoid them",
    ),
]


def backend_options(
    config: Any = None, fabric: str | None = None, dead_actuators: str | None = None
) -> dict[str, Any]:
    """The options a command passes to its backend (only those given)."""
    given = (("config", config), ("fabric", fabric), ("dead_actuators", dead_actuators))
    return {k: v for k, v in given if v is not None}


def print_json(payload: Any) -> None:
    """Print ``payload`` as indented JSON on stdout."""
    typer.echo(json.dumps(payload, indent=2))


def parse_point(text: str) -> tuple[float, float]:
    """Parse ``X,Y`` in metres; :class:`ConfigError` on anything else."""
    parts = text.split(",")
    try:
        x, y = (float(part) for part in parts)
    except ValueError:
        raise ConfigError(f"bad point {text!r}: expected X,Y in metres, e.g. 0.25,-0.1") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"bad point {text!r}: coordinates must be finite")
    return x, y


def parse_route(text: str) -> list[int]:
    """Parse a module list such as ``0,1,3`` or ``M0,M1,M3``."""
    try:
        return [int(part.strip().lstrip("Mm")) for part in text.split(",") if part.strip()]
    except ValueError:
        raise ConfigError(f"bad route {text!r}: expected module ids such as 0,1,3") from None


SheetOption = Annotated[
    str,
    typer.Option(
        "--fabric",
        help="the sheet: draped (the paper's, default) or taut; with --backend surface, the "
        "surface parameters fitted to that sheet",
    ),
]
"""``--fabric`` of the experiments and ``reproduce`` (a value, not optional)."""
FabricConfigOption = Annotated[
    Path | None,
    typer.Option("--fabric-config", help="a fabric config YAML (e.g. a calibration) to run on"),
]
SheetTuningOption = Annotated[
    bool,
    typer.Option(
        "--sheet-tuning",
        help="run under the sheet's control tuning alone, without the backend's own over it "
        "(the surface's): to compare the two backends under one controller",
    ),
]

ExecutorOption = Annotated[
    str,
    typer.Option(
        "--executor",
        help="where trials run: local (this machine: --jobs processes) or ray (Ray tasks; "
        "needs the cluster extra of mantagrid, docs/cluster.md)",
    ),
]
AddressOption = Annotated[
    str | None,
    typer.Option(
        "--address",
        help="--executor ray: local (start a local Ray instance on 127.0.0.1, default), auto "
        "(the running cluster), HOST:PORT (its head) or ray://HOST:PORT (Ray Client)",
    ),
]


def check_executor(executor: str, address: str | None) -> Any:
    """``--executor`` and ``--address`` as an
    :class:`~mantagrid.experiments.executors.ExecutorSpec`, checked before any work: a bad
    value, or Ray not installed, is one line (exit 2)."""
    from mantagrid.experiments.executor_spec import executor_spec

    return executor_spec(executor, address)

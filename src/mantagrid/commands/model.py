"""``mantagrid model``: build the MuJoCo fabric model of a platform, print its sheet and sizes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mantagrid.commands.common import (
    FabricOption,
    GridOption,
    JsonOption,
    PitchOption,
    print_json,
)


def model(
    grid: GridOption = "2x2",
    pitch: PitchOption = 0.5,
    obj: Annotated[
        list[str] | None, typer.Option("--object", help="object name or spec; repeatable")
    ] = None,
    xml: Annotated[Path | None, typer.Option("--xml", help="also write the model as MJCF")] = None,
    fabric: FabricOption = None,
    as_json: JsonOption = False,
) -> None:
    """Build the MuJoCo model of a platform: print its sheet and its size counts."""
    from mantagrid.layout import Layout
    from mantagrid.objects import resolve_object, with_name
    from mantagrid.outputs import check_output_file
    from mantagrid.platform.base import check_fits

    if xml is not None:
        check_output_file(xml, "--xml")

    lay = Layout.from_grid(grid, pitch_m=pitch)
    specs = [resolve_object(text) for text in (obj or [])]
    for spec in specs:
        check_fits(spec, lay)
    specs = [with_name(s, f"{s.name}{i}") if len(specs) > 1 else s for i, s in enumerate(specs)]
    from mantagrid.platform import fabric as fabric_backend  # after the checks: no MuJoCo

    config = fabric_backend.FabricPlatformConfig.for_sheet(fabric)
    progress = None if as_json else (lambda line: typer.echo(line, err=True))
    spec, _ = fabric_backend.build_spec(lay, config, specs, progress)
    built = fabric_backend.build_model(lay, config, specs)
    if xml is not None:
        xml.parent.mkdir(parents=True, exist_ok=True)
        xml.write_text(spec.to_xml(), encoding="utf-8")
    sheet = fabric_backend.sheet_summary(built.sheet)
    if isinstance(config.fabric, fabric_backend.DrapedSheet):
        sheet["slack_ratio"] = config.fabric.slack_ratio
    if as_json:
        print_json({"grid": lay.grid, "sheet": sheet, **built.sizes})
    else:
        typer.echo("sheet: " + ", ".join(f"{k}={v}" for k, v in sheet.items()))
        typer.echo(", ".join(f"{k}={v}" for k, v in built.sizes.items()))


def register(app: typer.Typer) -> None:
    """Add ``model`` to the top-level app."""
    app.command("model")(model)

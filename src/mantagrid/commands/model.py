"""``mantagrid model``: build the MuJoCo fabric model of a platform, print its sizes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mantagrid.commands.common import GridOption, JsonOption, PitchOption, print_json


def model(
    grid: GridOption = "2x2",
    pitch: PitchOption = 0.5,
    obj: Annotated[
        list[str] | None, typer.Option("--object", help="object name or spec; repeatable")
    ] = None,
    xml: Annotated[Path | None, typer.Option("--xml", help="also write the model as MJCF")] = None,
    as_json: JsonOption = False,
) -> None:
    """Build the MuJoCo model of a platform and print its size counts."""
    from mantagrid.layout import Layout
    from mantagrid.objects import resolve_object, with_name

    lay = Layout.from_grid(grid, pitch_m=pitch)
    specs = [resolve_object(text) for text in (obj or [])]
    specs = [with_name(s, f"{s.name}{i}") if len(specs) > 1 else s for i, s in enumerate(specs)]
    from mantagrid.platform import fabric  # after the input checks: they need no MuJoCo

    spec, _ = fabric.build_spec(lay, fabric.FabricPlatformConfig(), specs)
    built = fabric.build_model(lay, fabric.FabricPlatformConfig(), specs)
    if xml is not None:
        xml.write_text(spec.to_xml())
    sizes = built.sizes
    if as_json:
        print_json({"grid": lay.grid, **sizes})
    else:
        typer.echo(", ".join(f"{k}={v}" for k, v in sizes.items()))


def register(app: typer.Typer) -> None:
    """Add ``model`` to the top-level app."""
    app.command("model")(model)

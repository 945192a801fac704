"""``mantagrid hw``: the real platform's tools.

- ``mantagrid hw check --config FILE [--json]`` connects to every board and to the motion
  capture, and reports per board (id, port, firmware, axes, heights, faults, link error
  counters) and per object (rigid body, tracked, position in the platform frame). Exit
  status 0 when everything is there, 1 when something is missing or faulty, 2 for a bad
  config file (one line on stderr).

Run the platform itself with ``mantagrid reach --backend hardware --config FILE``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from mantagrid.commands.common import JsonOption, print_json

if TYPE_CHECKING:
    from mantagrid.platform.hardware.check import RigReport

ConfigArgument = Annotated[
    Path, typer.Option("--config", help="the platform YAML (boards, mocap, platform)")
]


def _print_table(report: RigReport) -> None:
    typer.echo(f"platform config: {report.source}")
    typer.echo("boards:")
    for b in report.boards:
        state = "ok" if b.ok else "FAULT" if b.connected else "MISSING"
        heights = " ".join(f"A{a}={h:+.4f}m" for a, h in sorted(b.heights_m.items()))
        link = b.link_counters
        errors = sum(
            link.get(k, 0)
            for k in ("checksum_errors", "malformed_replies", "sequence_errors", "timeouts")
        )
        firmware = b.firmware or "?"
        axes = "?" if b.axes is None else str(b.axes)
        typer.echo(
            f"  {b.id:<4} {state:<7} {b.port}  fw {firmware}  axes {axes}  {heights}  "
            f"link errors {errors}"
            + (f"  faults {b.faults}" if b.faults else "")
            + (f"  ({b.error})" if b.error else "")
        )
    version = f" (NatNet {report.natnet_version})" if report.natnet_version else ""
    typer.echo(f"objects{version}:")
    for o in report.objects:
        where = (
            "(" + ", ".join(f"{v:+.3f}" for v in o.position_m) + ") m"
            if o.position_m is not None
            else "-"
        )
        typer.echo(
            f"  {o.name:<12} rigid body {o.rigid_body!s:<8} "
            f"{'tracked' if o.tracked else 'NOT TRACKED':<11} {where}"
        )
    if report.mocap_error:
        typer.echo(f"mocap: {report.mocap_error}")
    problems = report.problems()
    typer.echo("ready" if not problems else f"NOT READY: {len(problems)} problem(s)")
    for line in problems:
        typer.echo(f"  - {line}")


def check(config: ConfigArgument, as_json: JsonOption = False) -> None:
    """Connect to every board and the mocap; report what is there (exit 1 if not ready)."""
    from mantagrid.errors import HardwareConfigError
    from mantagrid.platform.hardware.check import check_rig
    from mantagrid.platform.hardware.config import load_platform_config

    try:
        platform_config = load_platform_config(config)
    except HardwareConfigError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    report = check_rig(platform_config)
    if as_json:
        print_json(report.to_dict())
    else:
        _print_table(report)
    if not report.ok:
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    """Add the ``hw`` command group to the top-level app."""
    group = typer.Typer(
        name="hw",
        help="The real platform: check the boards and the motion capture.",
        no_args_is_help=True,
    )
    group.command("check")(check)
    app.add_typer(group, name="hw")

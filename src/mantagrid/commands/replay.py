"""``mantagrid replay RUN_DIR``: a run folder in the browser viewer, with a timeline."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mantagrid.commands.view import HostOption, PortOption

RunDirArgument = Annotated[
    Path, typer.Argument(help="a run folder written by demo, reach, run or an experiment")
]


def register(app: typer.Typer) -> None:
    @app.command()
    def replay(
        run_dir: RunDirArgument,
        host: HostOption = "127.0.0.1",
        port: PortOption = 8080,
        at_s: Annotated[float, typer.Option("--at", help="open at this time (s)")] = 0.0,
    ) -> None:
        """Replay a run folder in the browser: scrub its timeline, play it, see its events.

        Shows the sheet (the recorded mesh, or rebuilt from the actuator heights), the
        actuators, the objects, targets, routes and the run's outcome. Needs the view extra.
        """
        from mantagrid.viewer.replay import serve_replay
        from mantagrid.viewer.replay_frames import load_replay
        from mantagrid.viewer.server import require_viser

        loaded = load_replay(run_dir)  # a bad folder is one line even without viser
        require_viser()
        typer.echo(
            f"{run_dir}: {len(loaded)} frames, {loaded.duration_s:.1f} s, "
            f"status {loaded.status}, sheet {loaded.sheet_source}"
        )
        for note in loaded.notes:
            typer.echo(f"  note: {note}")
        serve_replay(
            loaded,
            host=host,
            port=port,
            at_s=at_s,
            on_ready=lambda url: typer.echo(f"replay at {url} (Ctrl-C to stop)"),
        )

"""Progress shown on long work: one place for every display (rich, imported when shown).

- :class:`EpisodeProgress`: a loop recorder that shows what every program is doing and
  the simulated time, for a reach task or a multi-object run;
- :class:`CountProgress`: a bar over a number of items (an experiment's trials);
- :class:`NullProgress`: the do-nothing stand-in when progress is off.

Each is a context manager: the display is live inside the ``with`` block.
"""

from __future__ import annotations

from typing import Any

from mantagrid.events import Event
from mantagrid.recording.recorder import StepRecord

PHASE_EVENTS = frozenset({"phase", "pass_start", "retry", "handover"})
"""Program events whose message says what the program is doing now."""


class NullProgress:
    """A do-nothing stand-in for a live display when progress is off."""

    def __enter__(self) -> NullProgress:
        return self

    def __exit__(self, *args: object) -> None:
        return None

    def record_step(self, step: StepRecord) -> None:
        return None

    def record_event(self, event: Event, source: str | None) -> None:
        return None

    def advance(self, label: str) -> None:
        return None


class EpisodeProgress:
    """One line: each program's phase and what it last said it does, the simulated time.

    With one program the line reads ``<phase>: <last phase message>``; with several,
    ``name:phase`` for each.
    """

    def __init__(self, *, limit_s: float | None = None, width: int = 40) -> None:
        from rich.progress import Progress, TextColumn, TimeElapsedColumn

        limit = "" if limit_s is None else f" of at most {limit_s:g} s"
        self.width = width
        self._progress = Progress(
            TextColumn(f"[bold]{{task.description:<{width}}}"),
            TextColumn("sim {task.fields[sim_time]:6.1f} s" + limit),
            TimeElapsedColumn(),
        )
        self._task = self._progress.add_task("starting", total=None, sim_time=0.0)
        self._said: dict[str | None, str] = {}

    def __enter__(self) -> EpisodeProgress:
        self._progress.__enter__()
        return self

    def __exit__(self, *args: Any) -> None:
        self._progress.__exit__(*args)

    def record_event(self, event: Event, source: str | None) -> None:
        if event.kind in PHASE_EVENTS:
            self._said[source] = event.message

    def record_step(self, step: StepRecord) -> None:
        if len(step.requests) == 1:
            ((name, request),) = step.requests.items()
            text = f"{request.phase}: {self._said.get(name, 'starting')}"
        else:
            text = " ".join(f"{n}:{r.phase}" for n, r in step.requests.items())
        self._progress.update(
            self._task, description=text[: self.width], sim_time=step.observation.time_s
        )


class CountProgress:
    """A bar over ``total`` items, ``done`` of them finished already; shows the last one."""

    def __init__(self, description: str, total: int, done: int = 0) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._progress = Progress(
            TextColumn(f"[bold]{description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[last]}"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
        )
        self._task = self._progress.add_task(description, total=total, completed=done, last="")

    def __enter__(self) -> CountProgress:
        self._progress.__enter__()
        return self

    def __exit__(self, *args: Any) -> None:
        self._progress.__exit__(*args)

    def advance(self, label: str) -> None:
        self._progress.update(self._task, advance=1, last=label)

"""``events.jsonl``: one JSON object per line, flushed after every line; and its reader."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from mantagrid.errors import RunFolderError
from mantagrid.events import Event
from mantagrid.recording.plain import dumps, run_path

EVENTS_FILE = "events.jsonl"


class EventLog:
    """Appends events to a JSON-lines file; each line is flushed when written."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._closed = False
        try:
            self._file: IO[str] = open(path, "a", encoding="utf-8")  # noqa: SIM115 - close()
        except OSError as err:
            raise RunFolderError(f"cannot open {path}: {err}") from None

    @property
    def closed(self) -> bool:
        return self._closed

    def write(
        self,
        kind: str,
        message: str,
        *,
        time_s: float | None = None,
        data: Mapping[str, Any] | None = None,
    ) -> None:
        """Append one event. A data key that collides with ``time_s``, ``kind`` or
        ``message`` is written as ``data.<key>``."""
        if self._closed:
            raise RunFolderError(f"event log {self.path} is closed")
        record: dict[str, Any] = {}
        if time_s is not None:
            record["time_s"] = time_s
        record["kind"] = str(kind)
        record["message"] = str(message)
        for key, value in (data or {}).items():
            record[f"data.{key}" if key in record or key == "time_s" else key] = value
        line = dumps(record, where=f"event {kind!r}")
        try:
            self._file.write(line + "\n")
            self._file.flush()
        except OSError as err:
            raise RunFolderError(f"cannot write {self.path}: {err}") from None

    def write_event(self, event: Event, **extra: Any) -> None:
        """Append an :class:`~mantagrid.events.Event` (``extra`` keys added to its data)."""
        self.write(event.kind, event.message, time_s=event.time_s, data={**extra, **event.data})

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._file.close()
        except OSError as err:
            raise RunFolderError(f"cannot close {self.path}: {err}") from None


def read_events(run_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The events of a run, in order. A truncated last line (crash mid-write) is skipped."""
    path = run_path(run_dir) / EVENTS_FILE
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise RunFolderError(f"cannot read {path}: {err.strerror or err}") from None
    lines = text.split("\n")
    events: list[dict[str, Any]] = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            if number == len(lines):  # last line without a newline: cut off by a crash
                break
            raise RunFolderError(f"{path} line {number} is not valid JSON") from None
        if not isinstance(record, dict):
            raise RunFolderError(f"{path} line {number} is not a JSON object")
        events.append(record)
    return events

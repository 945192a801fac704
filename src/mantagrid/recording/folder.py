"""A run folder: what one run leaves on disk, written as it goes.

::

    config.yaml            the resolved config (written at open)
    metadata.json          versions, git SHA, seed, command line, start/end time, status
    events.jsonl           one JSON object per line, flushed after every line (EventLog)
    trajectory/part-00000.parquet, ...
                           one row per control step, in numbered parts (TrajectoryWriter)
    summary.json           written by :meth:`RunFolder.write_summary`

:class:`RunFolder` owns the folder, its config, metadata and summary, and holds the
folder's :class:`~mantagrid.recording.event_log.EventLog` (``.events``) and
:class:`~mantagrid.recording.trajectory.TrajectoryWriter` (``.trajectory``). JSON written
here is strict: numpy values become plain numbers and lists, paths strings, non-finite
floats ``null``.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from collections.abc import Mapping
from pathlib import Path, PurePath
from types import TracebackType
from typing import Any

from mantagrid.errors import RunFolderError
from mantagrid.interrupts import interrupted_status
from mantagrid.recording.event_log import EVENTS_FILE, EventLog
from mantagrid.recording.metadata import environment_metadata, utc_now
from mantagrid.recording.plain import dump_yaml, dumps, one_line, run_path, to_plain, write_atomic
from mantagrid.recording.trajectory import (
    DEFAULT_FLUSH_INTERVAL_S,
    TRAJECTORY_DIR,
    Clock,
    TrajectoryWriter,
    check_flush_interval,
)

CONFIG_FILE = "config.yaml"
METADATA_FILE = "metadata.json"
SUMMARY_FILE = "summary.json"

log = logging.getLogger(__name__)


def _claim(folder: Path) -> None:
    """Create ``folder`` (and its trajectory folder) unless it exists and is not empty."""
    if folder.exists():
        if not folder.is_dir():
            raise RunFolderError(f"run folder {folder} exists and is not a folder")
        if any(folder.iterdir()):
            raise RunFolderError(
                f"run folder {folder} already exists and is not empty; "
                "choose a new path (run folders are never overwritten)"
            )
    try:
        (folder / TRAJECTORY_DIR).mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise RunFolderError(f"cannot create run folder {folder}: {err.strerror}") from None


def _new_folder(root: Path, name: str, stamp: str) -> Path:
    if not name or any(sep in name for sep in ("/", "\\")) or name in (".", ".."):
        raise RunFolderError(f"bad run name {name!r}: use a plain name without slashes")
    folder = root / f"{stamp}-{name}"
    suffix = 1
    while folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        folder = root / f"{stamp}-{name}-{suffix}"
        suffix += 1
    return folder


class RunFolder:
    """Creates a run folder and writes it incrementally; a context manager.

    ``RunFolder(path)`` writes into ``path`` (created if missing; an existing empty folder
    is used, a non-empty one refused). ``RunFolder(root=R, name=N)`` creates
    ``R/<UTC timestamp>-N`` (``R`` defaults to ``runs``). The folder, ``config.yaml``,
    ``metadata.json`` and ``events.jsonl`` exist once the constructor returns. Leaving a
    ``with`` block on an exception marks the run ``failed: <message>`` after flushing what
    is buffered; the exception propagates.
    """

    def __init__(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        root: str | os.PathLike[str] | None = None,
        name: str = "run",
        config: Mapping[str, Any] | None = None,
        seed: int | None = None,
        flush_interval_s: float = DEFAULT_FLUSH_INTERVAL_S,
        clock: Clock | None = None,
    ) -> None:
        if path is not None and root is not None:
            raise RunFolderError("give either a run folder path or a root, not both")
        # convert the config first so that a bad config leaves no folder behind
        config_text = dump_yaml(to_plain(dict(config or {}), where="config"))
        start = utc_now()
        if path is not None:
            self.path = Path(path)
        else:
            base = Path(root if root is not None else "runs")
            self.path = _new_folder(base, name, start.strftime("%Y%m%dT%H%M%SZ"))
        kwargs = {} if clock is None else {"clock": clock}
        check_flush_interval(flush_interval_s)  # before anything is created
        _claim(self.path)
        self._closed = False
        self._status = "running"
        write_atomic(self.path / CONFIG_FILE, config_text)
        self._metadata = environment_metadata(seed, start)
        self._write_metadata()
        self.trajectory = TrajectoryWriter(
            self.path / TRAJECTORY_DIR, flush_interval_s=flush_interval_s, **kwargs
        )
        self.events = EventLog(self.path / EVENTS_FILE)

    # ------------------------------------------------------------------ properties
    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def status(self) -> str:
        """``"running"``, ``"completed"``, ``"failed: <message>"`` or ``"interrupted: SIGTERM"``
        (the signal that stopped the run; SIGINT for Ctrl-C)."""
        return self._status

    @property
    def metadata(self) -> dict[str, Any]:
        """A copy of what ``metadata.json`` holds."""
        return json.loads(json.dumps(self._metadata))  # type: ignore[no-any-return]

    def path_for(self, name: str) -> Path:
        """Path of an extra file ``name`` (relative, may contain folders) in the run folder."""
        rel = PurePath(name)
        if not name or rel.is_absolute() or ".." in rel.parts:
            raise RunFolderError(f"bad file name {name!r}: give a relative path inside the run")
        target = self.path / rel
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise RunFolderError(f"cannot create {target.parent}: {err.strerror}") from None
        return target

    # ------------------------------------------------------------------ files
    def write_summary(self, summary: Mapping[str, Any]) -> Path:
        """Write (or replace) ``summary.json``."""
        if self._closed:
            raise RunFolderError(f"run folder {self.path} is closed")
        target = self.path / SUMMARY_FILE
        write_atomic(target, dumps(dict(summary), "summary", indent=2))
        return target

    def _write_metadata(self) -> None:
        write_atomic(self.path / METADATA_FILE, dumps(self._metadata, "metadata", indent=2) + "\n")

    # ------------------------------------------------------------------ close
    def close(self, status: str = "completed") -> None:
        """Flush the trajectory, close the event log and record end time and status.

        Every step is attempted even if an earlier one fails; the first failure is raised.
        Closing twice does nothing.
        """
        if self._closed:
            return
        self._closed = True
        self._status = status
        first_error: BaseException | None = None
        for step in (self.trajectory.close, self.events.close):
            try:
                step()
            except Exception as err:
                first_error = first_error or err
        self._metadata["end_time"] = utc_now().isoformat(timespec="microseconds")
        self._metadata["status"] = status
        try:
            self._write_metadata()
        except Exception as err:
            first_error = first_error or err
        if first_error is not None:
            raise first_error

    def fail(self, message: str) -> None:
        """Close the run with status ``failed: <message>``."""
        self.close(f"failed: {one_line(message) or 'unknown error'}")

    def __enter__(self) -> RunFolder:
        if self._closed:
            raise RunFolderError(f"run folder {self.path} is closed")
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if exc is None:
            self.close()
            return
        if isinstance(exc, KeyboardInterrupt):  # Ctrl-C, or SIGTERM/SIGHUP (interrupts)
            status = interrupted_status(exc)
            with contextlib.suppress(Exception):
                self.close(status)
            log.warning("run folder %s kept, marked %r", self.path, status)
            return
        message = one_line(str(exc))
        name = type(exc).__name__
        # a failure while closing must not hide the exception that ended the run
        with contextlib.suppress(Exception):
            self.fail(f"{name}: {message}" if message else name)


def read_metadata(run_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """The contents of ``metadata.json``."""
    path = run_path(run_dir) / METADATA_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise RunFolderError(f"cannot read {path}: {err.strerror or err}") from None
    except json.JSONDecodeError:
        raise RunFolderError(f"{path} is not valid JSON") from None
    if not isinstance(data, dict):
        raise RunFolderError(f"{path} does not hold a JSON object")
    return data

"""Run folders: what one experiment run leaves on disk, written as it goes.

A run folder holds::

    config.yaml            the resolved config (written at open)
    metadata.json          versions, git SHA, seed, command line, start/end time, status
    events.jsonl           one JSON object per line, flushed after every line
    trajectory/part-00000.parquet, part-00001.parquet, ...
                           one row per control step, in numbered parts
    summary.json           written by :meth:`RunWriter.write_summary`

A parquet file cannot be read before its footer is written, so the trajectory is written as
numbered part files: rows are buffered and a part is written whenever ``flush_interval_s``
of wall-clock time has passed since the last one, and at close. A crash therefore loses at
most the last ``flush_interval_s`` of rows. Each part is written under a temporary name and
renamed, so a part file on disk is always complete.

Trajectory columns: ``time_s``; per tracked object ``NAME``: ``NAME.x``, ``NAME.y``,
``NAME.z``, ``NAME.qw``, ``NAME.qx``, ``NAME.qy``, ``NAME.qz``, ``NAME.valid``,
``NAME.stamp_s``; per actuator ``i``: ``cmd.a{i}`` (commanded, before clamping),
``applied.a{i}`` (in force after clamping) and ``meas.a{i}`` (measured height).

JSON written here is strict JSON: numpy scalars and arrays become plain numbers and lists,
tuples become lists, paths become strings and non-finite floats (NaN, infinity) become
``null``.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import metadata as _metadata
from pathlib import Path, PurePath
from types import TracebackType
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mantagrid.errors import RunFolderError
from mantagrid.platform.base import Observation

CONFIG_FILE = "config.yaml"
METADATA_FILE = "metadata.json"
EVENTS_FILE = "events.jsonl"
SUMMARY_FILE = "summary.json"
TRAJECTORY_DIR = "trajectory"
PART_PATTERN = "part-*.parquet"

DEFAULT_FLUSH_INTERVAL_S = 1.0
GIT_TIMEOUT_S = 2.0

POSE_FIELDS = ("x", "y", "z", "qw", "qx", "qy", "qz", "valid", "stamp_s")
"""Per-object column suffixes, in column order."""

ACTUATOR_PREFIXES = ("cmd", "applied", "meas")
"""Per-actuator column prefixes, in column order."""

_SCHEMA_OBJECTS_KEY = b"mantagrid.objects"
_SCHEMA_ACTUATORS_KEY = b"mantagrid.n_actuators"


# ---------------------------------------------------------------------- plain values
def to_plain(value: Any, *, where: str = "value") -> Any:
    """``value`` as plain JSON/YAML data (dict, list, str, int, float, bool, None).

    numpy scalars and arrays become Python numbers and lists, tuples and sets become lists,
    paths become strings, non-finite floats become ``None``. Raises :class:`RunFolderError`
    for anything else.
    """
    # exact conversions: np.float64 subclasses float and np.str_ subclasses str
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, str):
        return str(value)
    if isinstance(value, np.ndarray):
        return [to_plain(item, where=where) for item in value.tolist()]
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, Mapping):
        return {str(key): to_plain(item, where=f"{where}.{key}") for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(item, where=where) for item in value]
    if isinstance(value, (set, frozenset)):
        return [to_plain(item, where=where) for item in sorted(value, key=repr)]
    raise RunFolderError(
        f"cannot write {where} of type {type(value).__name__}: "
        "only numbers, strings, booleans, None, lists, dicts and numpy values are allowed"
    )


def _dumps(value: Any, where: str) -> str:
    return json.dumps(to_plain(value, where=where), allow_nan=False)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as err:
        raise RunFolderError(f"cannot write {path}: {err.strerror or err}") from None


def _utc_now() -> _dt.datetime:
    return _dt.datetime.now(_dt.timezone.utc)


def _one_line(text: str) -> str:
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[0] if lines else ""


# ---------------------------------------------------------------------- environment
def git_sha(directory: Path | None = None) -> str | None:
    """``git rev-parse HEAD`` in ``directory`` (default: this package's), or None."""
    where = directory if directory is not None else Path(__file__).resolve().parent
    try:
        done = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=where,
            capture_output=True,
            text=True,
            timeout=GIT_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    sha = done.stdout.strip()
    if done.returncode != 0 or not sha:
        return None
    return sha


def package_version(name: str) -> str | None:
    """Installed version of a distribution (without importing it), or None."""
    try:
        return _metadata.version(name)
    except _metadata.PackageNotFoundError:
        return None


def _environment_metadata(seed: int | None, start: _dt.datetime) -> dict[str, Any]:
    from mantagrid import __version__

    return {
        "mantagrid_version": __version__,
        "git_sha": git_sha(),
        "seed": seed,
        "start_time": start.isoformat(timespec="microseconds"),
        "end_time": None,
        "status": "running",
        "argv": list(sys.argv),
        "python_version": sys.version.split()[0],
        "packages": {name: package_version(name) for name in ("numpy", "mujoco", "pyarrow")},
    }


# ---------------------------------------------------------------------- trajectory schema
@dataclass(frozen=True)
class _TrajectorySchema:
    objects: tuple[str, ...]
    n_actuators: int

    @property
    def columns(self) -> list[str]:
        cols = ["time_s"]
        cols += [f"{name}.{f}" for name in self.objects for f in POSE_FIELDS]
        cols += [f"{p}.a{i}" for p in ACTUATOR_PREFIXES for i in range(self.n_actuators)]
        return cols

    def arrow_schema(self) -> Any:
        import pyarrow as pa

        fields = [
            pa.field(col, pa.bool_() if col.endswith(".valid") else pa.float64())
            for col in self.columns
        ]
        meta = {
            _SCHEMA_OBJECTS_KEY: json.dumps(list(self.objects)).encode(),
            _SCHEMA_ACTUATORS_KEY: str(self.n_actuators).encode(),
        }
        return pa.schema(fields, metadata=meta)


def _vector(values: ArrayLike, what: str) -> NDArray[np.float64]:
    try:
        return np.asarray(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise RunFolderError(f"{what} must be a vector of numbers") from None


# ---------------------------------------------------------------------- writer
class RunWriter:
    """Creates a run folder and writes it incrementally; a context manager.

    ``RunWriter(path)`` writes into ``path`` (created if missing; an existing empty folder is
    used, an existing non-empty one is refused). ``RunWriter(root=R, name=N)`` creates
    ``R/<UTC timestamp>-N`` (``R`` defaults to ``runs``). The folder, ``config.yaml``,
    ``metadata.json`` and
    ``events.jsonl`` are written when the writer is constructed. On leaving a ``with`` block
    because of an exception the run is marked ``failed: <message>`` and everything buffered
    is flushed; the exception propagates.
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
    ) -> None:
        if not (isinstance(flush_interval_s, (int, float)) and flush_interval_s >= 0):
            raise RunFolderError(f"flush_interval_s must be >= 0 seconds, got {flush_interval_s!r}")
        if path is not None and root is not None:
            raise RunFolderError("give either a run folder path or a root, not both")
        # convert the config first so that a bad config leaves no folder behind
        config_text = _dump_yaml(to_plain(dict(config or {}), where="config"))
        self._start = _utc_now()
        self.flush_interval_s = float(flush_interval_s)
        self.path = self._make_folder(path, root, name)
        self._closed = False
        self._status = "running"
        self._schema: _TrajectorySchema | None = None
        self._rows: dict[str, list[Any]] = {}
        self._n_buffered = 0
        self._n_parts = 0
        self._n_rows = 0
        self._last_flush = time.monotonic()

        _write_atomic(self.path / CONFIG_FILE, config_text)
        self._metadata = _environment_metadata(seed, self._start)
        self._write_metadata()
        try:
            self._events: IO[str] = open(  # noqa: SIM115 - closed in close()
                self.path / EVENTS_FILE, "a", encoding="utf-8"
            )
        except OSError as err:
            raise RunFolderError(f"cannot open {self.path / EVENTS_FILE}: {err}") from None

    # ------------------------------------------------------------------ folder
    def _make_folder(
        self,
        path: str | os.PathLike[str] | None,
        root: str | os.PathLike[str] | None,
        name: str,
    ) -> Path:
        if path is not None:
            folder = Path(path)
            self._claim(folder)
            return folder
        if not name or any(sep in name for sep in ("/", "\\")) or name in (".", ".."):
            raise RunFolderError(f"bad run name {name!r}: use a plain name without slashes")
        base = Path(root if root is not None else "runs")
        stamp = self._start.strftime("%Y%m%dT%H%M%SZ")
        folder = base / f"{stamp}-{name}"
        suffix = 1
        while folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
            folder = base / f"{stamp}-{name}-{suffix}"
            suffix += 1
        self._claim(folder)
        return folder

    @staticmethod
    def _claim(folder: Path) -> None:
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

    # ------------------------------------------------------------------ properties
    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def status(self) -> str:
        """``"running"``, ``"completed"`` or ``"failed: <message>"``."""
        return self._status

    @property
    def metadata(self) -> dict[str, Any]:
        """A copy of what ``metadata.json`` holds."""
        return json.loads(json.dumps(self._metadata))  # type: ignore[no-any-return]

    @property
    def rows_written(self) -> int:
        """Rows logged so far (buffered ones included)."""
        return self._n_rows

    @property
    def parts_written(self) -> int:
        return self._n_parts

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

    # ------------------------------------------------------------------ logging
    def _check_open(self) -> None:
        if self._closed:
            raise RunFolderError(f"run writer for {self.path} is closed")

    def log_event(
        self, kind: str, message: str, *, time_s: float | None = None, **data: Any
    ) -> None:
        """Append one event to ``events.jsonl`` (flushed at once)."""
        self._check_open()
        self._write_event(kind, message, time_s, data)

    def _write_event(
        self, kind: str, message: str, time_s: float | None, data: Mapping[str, Any]
    ) -> None:
        record: dict[str, Any] = {}
        if time_s is not None:
            record["time_s"] = time_s
        record["kind"] = str(kind)
        record["message"] = str(message)
        for key, value in data.items():
            record[f"data.{key}" if key in record or key == "time_s" else key] = value
        line = _dumps(record, where=f"event {kind!r}")
        try:
            self._events.write(line + "\n")
            self._events.flush()
        except OSError as err:
            raise RunFolderError(f"cannot write {self.path / EVENTS_FILE}: {err}") from None

    def log_step(self, observation: Observation, commanded: ArrayLike) -> None:
        """Record one trajectory row, and the observation's events."""
        self._check_open()
        cmd = _vector(commanded, "commanded")
        applied = _vector(observation.applied_commands, "applied_commands")
        meas = _vector(observation.actuator_heights, "actuator_heights")
        if not cmd.size == applied.size == meas.size:
            raise RunFolderError(
                f"actuator vectors differ in length: commanded {cmd.size}, "
                f"applied {applied.size}, measured {meas.size}"
            )
        names = tuple(observation.objects)
        if self._schema is None:
            self._schema = _TrajectorySchema(names, cmd.size)
            self._rows = {col: [] for col in self._schema.columns}
        elif set(names) != set(self._schema.objects) or cmd.size != self._schema.n_actuators:
            raise RunFolderError(
                f"trajectory row at t={observation.time_s:g} s has objects "
                f"[{', '.join(names)}] and {cmd.size} actuators; the run started with "
                f"[{', '.join(self._schema.objects)}] and {self._schema.n_actuators}"
            )

        rows = self._rows
        rows["time_s"].append(float(observation.time_s))
        for name in self._schema.objects:
            pose = observation.objects[name]
            pos = _vector(pose.position, f"position of {name!r}")
            quat = _vector(pose.quaternion, f"quaternion of {name!r}")
            if pos.size != 3 or quat.size != 4:
                raise RunFolderError(
                    f"pose of {name!r} needs 3 position and 4 quaternion values, "
                    f"got {pos.size} and {quat.size}"
                )
            for suffix, value in zip(("x", "y", "z"), pos, strict=True):
                rows[f"{name}.{suffix}"].append(float(value))
            for suffix, value in zip(("qw", "qx", "qy", "qz"), quat, strict=True):
                rows[f"{name}.{suffix}"].append(float(value))
            rows[f"{name}.valid"].append(bool(pose.valid))
            rows[f"{name}.stamp_s"].append(float(pose.timestamp_s))
        for prefix, vector in zip(ACTUATOR_PREFIXES, (cmd, applied, meas), strict=True):
            for i, value in enumerate(vector):
                rows[f"{prefix}.a{i}"].append(float(value))
        self._n_buffered += 1
        self._n_rows += 1

        for event in observation.events:
            self._write_event(event.kind, event.message, event.time_s, event.data)

        if time.monotonic() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        """Write buffered rows as a new part file now (nothing if the buffer is empty)."""
        self._last_flush = time.monotonic()
        if self._schema is None or self._n_buffered == 0:
            return
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pydict(self._rows, schema=self._schema.arrow_schema())
        final = self.path / TRAJECTORY_DIR / f"part-{self._n_parts:05d}.parquet"
        tmp = final.with_name(f".{final.name}.tmp")
        try:
            pq.write_table(table, tmp)
            os.replace(tmp, final)
        except OSError as err:
            raise RunFolderError(f"cannot write trajectory part {final}: {err}") from None
        self._n_parts += 1
        self._n_buffered = 0
        self._rows = {col: [] for col in self._rows}

    # ------------------------------------------------------------------ files
    def write_summary(self, summary: Mapping[str, Any]) -> Path:
        """Write (or replace) ``summary.json``."""
        self._check_open()
        target = self.path / SUMMARY_FILE
        _write_atomic(target, json.dumps(to_plain(dict(summary), where="summary"), indent=2))
        return target

    def _write_metadata(self) -> None:
        text = json.dumps(to_plain(self._metadata, where="metadata"), indent=2)
        _write_atomic(self.path / METADATA_FILE, text + "\n")

    # ------------------------------------------------------------------ close
    def close(self, status: str = "completed") -> None:
        """Flush the trajectory, close ``events.jsonl`` and record end time and status.

        Every step is attempted even if an earlier one fails; the first failure is raised.
        Closing twice does nothing.
        """
        if self._closed:
            return
        self._closed = True
        self._status = status
        first_error: BaseException | None = None
        try:
            self.flush()
        except Exception as err:
            first_error = err
        try:
            self._events.close()
        except OSError as err:
            first_error = first_error or RunFolderError(f"cannot close events file: {err}")
        self._metadata["end_time"] = _utc_now().isoformat(timespec="microseconds")
        self._metadata["status"] = status
        try:
            self._write_metadata()
        except Exception as err:
            first_error = first_error or err
        if first_error is not None:
            raise first_error

    def fail(self, message: str) -> None:
        """Close the run with status ``failed: <message>``."""
        self.close(f"failed: {_one_line(message) or 'unknown error'}")

    def __enter__(self) -> RunWriter:
        self._check_open()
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
        message = _one_line(str(exc))
        name = type(exc).__name__
        # a failure while closing must not hide the exception that ended the run
        with contextlib.suppress(Exception):
            self.fail(f"{name}: {message}" if message else name)


def _dump_yaml(data: Any) -> str:
    import yaml

    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


# ---------------------------------------------------------------------- readers
def _run_path(run_dir: str | os.PathLike[str]) -> Path:
    path = Path(run_dir)
    if not path.is_dir():
        raise RunFolderError(f"run folder {path} does not exist or is not a folder")
    return path


def read_trajectory(run_dir: str | os.PathLike[str]) -> Any:
    """All trajectory parts of a run, concatenated in order, as a ``pyarrow.Table``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = _run_path(run_dir)
    parts = sorted((path / TRAJECTORY_DIR).glob(PART_PATTERN))
    if not parts:
        raise RunFolderError(f"run folder {path} has no trajectory parts in {TRAJECTORY_DIR}/")
    tables = []
    for part in parts:
        try:
            tables.append(pq.read_table(part))
        except (OSError, pa.ArrowException) as err:
            raise RunFolderError(
                f"cannot read trajectory part {part}: {_one_line(str(err))}"
            ) from None
    try:
        return pa.concat_tables(tables)
    except pa.ArrowException as err:
        raise RunFolderError(
            f"trajectory parts of {path} do not share one schema: {_one_line(str(err))}"
        ) from None


def read_events(run_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The events of a run, in order. A truncated last line (crash mid-write) is skipped."""
    path = _run_path(run_dir) / EVENTS_FILE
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


def read_metadata(run_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """The contents of ``metadata.json``."""
    path = _run_path(run_dir) / METADATA_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise RunFolderError(f"cannot read {path}: {err.strerror or err}") from None
    except json.JSONDecodeError:
        raise RunFolderError(f"{path} is not valid JSON") from None
    if not isinstance(data, dict):
        raise RunFolderError(f"{path} does not hold a JSON object")
    return data


def object_names(table: Any) -> list[str]:
    """Names of the tracked objects in a trajectory table, in column order."""
    meta = table.schema.metadata or {}
    if _SCHEMA_OBJECTS_KEY in meta:
        names = json.loads(meta[_SCHEMA_OBJECTS_KEY])
        return [str(name) for name in names]
    columns = set(table.column_names)
    found = []
    for col in table.column_names:
        if col.endswith(".x"):
            name = col[:-2]
            if all(f"{name}.{f}" in columns for f in POSE_FIELDS):
                found.append(name)
    return found


def object_track(table: Any, name: str) -> NDArray[np.float64]:
    """Array (N, 2) of an object's tracked xy, one row per trajectory row."""
    if name not in object_names(table):
        known = ", ".join(object_names(table)) or "none"
        raise RunFolderError(f"no object {name!r} in the trajectory; objects: {known}")
    xs = np.asarray(table.column(f"{name}.x").to_numpy(), dtype=np.float64)
    ys = np.asarray(table.column(f"{name}.y").to_numpy(), dtype=np.float64)
    return np.column_stack([xs, ys])


def actuator_count(table: Any) -> int:
    """Number of actuators in a trajectory table."""
    meta = table.schema.metadata or {}
    if _SCHEMA_ACTUATORS_KEY in meta:
        return int(meta[_SCHEMA_ACTUATORS_KEY])
    return sum(1 for col in table.column_names if col.startswith("cmd.a"))


def actuator_array(table: Any, prefix: str = "meas") -> NDArray[np.float64]:
    """Array (N, n_actuators) of the ``cmd``, ``applied`` or ``meas`` columns."""
    if prefix not in ACTUATOR_PREFIXES:
        raise RunFolderError(
            f"bad actuator column prefix {prefix!r}: use one of {', '.join(ACTUATOR_PREFIXES)}"
        )
    n = actuator_count(table)
    if n == 0:
        return np.zeros((table.num_rows, 0), dtype=np.float64)
    cols = [
        np.asarray(table.column(f"{prefix}.a{i}").to_numpy(), dtype=np.float64) for i in range(n)
    ]
    return np.column_stack(cols)


__all__ = [
    "ACTUATOR_PREFIXES",
    "POSE_FIELDS",
    "RunWriter",
    "actuator_array",
    "actuator_count",
    "git_sha",
    "object_names",
    "object_track",
    "package_version",
    "read_events",
    "read_metadata",
    "read_trajectory",
    "to_plain",
]

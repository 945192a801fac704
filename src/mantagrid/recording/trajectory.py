"""The trajectory of a run: one row per control step, written as numbered parquet parts.

A parquet file cannot be read before its footer is written, so rows are buffered and a part
``trajectory/part-NNNNN.parquet`` is written whenever ``flush_interval_s`` has passed on the
writer's clock since the last one, and at close: a crash loses at most the last
``flush_interval_s`` of rows. Where a part takes long to write (a large grid has thousands
of actuator columns), the interval stretches to :data:`WRITE_TIME_FACTOR` times the time the
last part took, so writing never takes more than about a tenth of the run; a crash then
loses at most that longer interval. Each part is written under a temporary name and renamed, so a
part file on disk is always complete. The clock is injectable (``clock=``), so flushing is
tested without sleeping.

Columns: ``time_s``; per tracked object ``NAME``: ``NAME.x``, ``NAME.y``, ``NAME.z``,
``NAME.qw``, ``NAME.qx``, ``NAME.qy``, ``NAME.qz``, ``NAME.valid``, ``NAME.stamp_s``; per
actuator ``i``: ``cmd.a{i}`` (commanded, before clamping), ``applied.a{i}`` (in force after
clamping) and ``meas.a{i}`` (measured height).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mantagrid.errors import RunFolderError
from mantagrid.platform.base import Observation
from mantagrid.recording.plain import one_line, run_path

TRAJECTORY_DIR = "trajectory"
PART_PATTERN = "part-*.parquet"
DEFAULT_FLUSH_INTERVAL_S = 1.0

POSE_FIELDS = ("x", "y", "z", "qw", "qx", "qy", "qz", "valid", "stamp_s")
"""Per-object column suffixes, in column order."""

ACTUATOR_PREFIXES = ("cmd", "applied", "meas")
"""Per-actuator column prefixes, in column order."""

_SCHEMA_OBJECTS_KEY = b"mantagrid.objects"
_SCHEMA_ACTUATORS_KEY = b"mantagrid.n_actuators"

Clock = Callable[[], float]
_POSE_VALUES = ("x", "y", "z", "qw", "qx", "qy", "qz")


@dataclass(frozen=True)
class TrajectorySchema:
    """The columns of a run's trajectory: its objects and its number of actuators."""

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


def check_flush_interval(value: float) -> float:
    """``value`` as seconds between parts; :class:`RunFolderError` unless it is >= 0."""
    if not (isinstance(value, (int, float)) and value >= 0):
        raise RunFolderError(f"flush_interval_s must be >= 0 seconds, got {value!r}")
    return float(value)


def _vector(values: ArrayLike, what: str) -> NDArray[np.float64]:
    try:
        return np.asarray(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise RunFolderError(f"{what} must be a vector of numbers") from None


WRITE_TIME_FACTOR = 10.0
"""The interval between parts is at least this many times the time the last part took."""


class TrajectoryWriter:
    """Buffers trajectory rows and writes them as parquet parts into ``directory``."""

    def __init__(
        self,
        directory: Path,
        *,
        flush_interval_s: float = DEFAULT_FLUSH_INTERVAL_S,
        clock: Clock = time.monotonic,
    ) -> None:
        self.directory = directory
        self.flush_interval_s = check_flush_interval(flush_interval_s)
        self._clock = clock
        self._schema: TrajectorySchema | None = None
        self._rows: dict[str, list[Any]] = {}
        self._n_buffered = 0
        self._n_parts = 0
        self._n_rows = 0
        self._closed = False
        self._last_flush = clock()
        self._last_write_s = 0.0
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise RunFolderError(f"cannot create {directory}: {err.strerror}") from None

    @property
    def rows_written(self) -> int:
        """Rows appended so far (buffered ones included)."""
        return self._n_rows

    @property
    def parts_written(self) -> int:
        return self._n_parts

    def append(self, observation: Observation, commanded: ArrayLike) -> None:
        """Add the row of one control step: the observation and the commands before clamping."""
        if self._closed:
            raise RunFolderError(f"trajectory writer for {self.directory} is closed")
        cmd = _vector(commanded, "commanded")
        applied = _vector(observation.applied_commands, "applied_commands")
        meas = _vector(observation.actuator_heights, "actuator_heights")
        if not cmd.size == applied.size == meas.size:
            raise RunFolderError(
                f"actuator vectors differ in length: commanded {cmd.size}, "
                f"applied {applied.size}, measured {meas.size}"
            )
        schema = self._schema_for(observation, cmd.size)
        rows = self._rows
        rows["time_s"].append(float(observation.time_s))
        for name in schema.objects:
            self._append_pose(name, observation)
        for prefix, vector in zip(ACTUATOR_PREFIXES, (cmd, applied, meas), strict=True):
            for i, value in enumerate(vector):
                rows[f"{prefix}.a{i}"].append(float(value))
        self._n_buffered += 1
        self._n_rows += 1
        if self._clock() - self._last_flush >= self.current_interval_s:
            self.flush()

    @property
    def current_interval_s(self) -> float:
        """The time between parts now: ``flush_interval_s``, or longer where writing a part
        is slow (:data:`WRITE_TIME_FACTOR` times the last part's writing time). An interval
        of 0 (a part per row) is never stretched."""
        if self.flush_interval_s == 0:
            return 0.0
        return max(self.flush_interval_s, WRITE_TIME_FACTOR * self._last_write_s)

    def _schema_for(self, observation: Observation, n_actuators: int) -> TrajectorySchema:
        names = tuple(observation.objects)
        if self._schema is None:
            self._schema = TrajectorySchema(names, n_actuators)
            self._rows = {col: [] for col in self._schema.columns}
        elif set(names) != set(self._schema.objects) or n_actuators != self._schema.n_actuators:
            raise RunFolderError(
                f"trajectory row at t={observation.time_s:g} s has objects "
                f"[{', '.join(names)}] and {n_actuators} actuators; the run started with "
                f"[{', '.join(self._schema.objects)}] and {self._schema.n_actuators}"
            )
        return self._schema

    def _append_pose(self, name: str, observation: Observation) -> None:
        pose = observation.objects[name]
        pos = _vector(pose.position, f"position of {name!r}")
        quat = _vector(pose.quaternion, f"quaternion of {name!r}")
        if pos.size != 3 or quat.size != 4:
            raise RunFolderError(
                f"pose of {name!r} needs 3 position and 4 quaternion values, "
                f"got {pos.size} and {quat.size}"
            )
        rows = self._rows
        for suffix, value in zip(_POSE_VALUES, (*pos, *quat), strict=True):
            rows[f"{name}.{suffix}"].append(float(value))
        rows[f"{name}.valid"].append(bool(pose.valid))
        rows[f"{name}.stamp_s"].append(float(pose.timestamp_s))

    def flush(self) -> None:
        """Write buffered rows as a new part file now (nothing if the buffer is empty)."""
        self._last_flush = self._clock()
        if self._schema is None or self._n_buffered == 0:
            return
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pydict(self._rows, schema=self._schema.arrow_schema())
        final = self.directory / f"part-{self._n_parts:05d}.parquet"
        tmp = final.with_name(f".{final.name}.tmp")
        try:
            pq.write_table(table, tmp)
            os.replace(tmp, final)
        except OSError as err:
            raise RunFolderError(f"cannot write trajectory part {final}: {err}") from None
        self._last_write_s = max(0.0, self._clock() - self._last_flush)
        self._n_parts += 1
        self._n_buffered = 0
        self._rows = {col: [] for col in self._rows}

    def close(self) -> None:
        """Write what is buffered; further appends raise."""
        if not self._closed:
            self._closed = True
            self.flush()


# ---------------------------------------------------------------------- readers
def read_trajectory(run_dir: str | os.PathLike[str]) -> Any:
    """All trajectory parts of a run, concatenated in order, as a ``pyarrow.Table``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = run_path(run_dir)
    parts = sorted((path / TRAJECTORY_DIR).glob(PART_PATTERN))
    if not parts:
        raise RunFolderError(f"run folder {path} has no trajectory parts in {TRAJECTORY_DIR}/")
    tables = []
    for part in parts:
        try:
            tables.append(pq.read_table(part))
        except (OSError, pa.ArrowException) as err:
            raise RunFolderError(
                f"cannot read trajectory part {part}: {one_line(str(err))}"
            ) from None
    try:
        return pa.concat_tables(tables)
    except pa.ArrowException as err:
        raise RunFolderError(
            f"trajectory parts of {path} do not share one schema: {one_line(str(err))}"
        ) from None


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

"""The simulated sheet's mesh, recorded at a low rate into a run folder, and its reader.

::

    sheet/faces.npy              (F, 3) int32 triangles, written once with the first sample
    sheet/part-00000.npz, ...    time_s (S,) float64, vertices (S, V, 3) float32

:class:`SheetRecorder` is a :class:`~mantagrid.recording.recorder.Recorder`: it takes the
vertex positions from a callable (the fabric's ``fabric_vertices``; this layer never sees
the platform) every ``every`` control periods, the first period included (and the last one
at close), and writes them
as numbered parts like the trajectory (:mod:`~mantagrid.recording.trajectory`): a part
whenever ``flush_interval_s`` has passed on its clock, and at close, each under a temporary
name and renamed, so every part on disk is complete and a crash loses at most the last
interval. Vertices are stored as float32 (about 0.1 µm at a metre), which halves the bytes;
what it costs is measured by ``benchmarks/sheet_recording.py`` (``docs/replay.md``).
"""

from __future__ import annotations

import io
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mantagrid.errors import RunFolderError
from mantagrid.events import Event
from mantagrid.recording.plain import one_line, run_path, write_atomic
from mantagrid.recording.recorder import StepRecord
from mantagrid.recording.trajectory import DEFAULT_FLUSH_INTERVAL_S, Clock, check_flush_interval

SHEET_DIR = "sheet"
FACES_FILE = "faces.npy"
SHEET_PART_PATTERN = "part-*.npz"

DEFAULT_EVERY = 2
"""Control periods between two recorded meshes at most (5 Hz at 0.1 s periods)."""

BUDGET_BYTES_PER_S = 32 * 1024
"""The default rate keeps the mesh under this many bytes per simulated second: every
:data:`DEFAULT_EVERY` periods up to about 1360 vertices (a 2x2 taut sheet has 121, an 8x8
one 1225: every 5 periods there), sparser on larger sheets."""

BYTES_PER_VERTEX = 12
"""Three float32 coordinates."""


def default_every(n_vertices: int, control_period_s: float) -> int:
    """Periods between two recorded meshes for a sheet of ``n_vertices``: the densest rate
    up to :data:`DEFAULT_EVERY` that stays within :data:`BUDGET_BYTES_PER_S`."""
    per_period = n_vertices * BYTES_PER_VERTEX / control_period_s
    return max(DEFAULT_EVERY, math.ceil(per_period / BUDGET_BYTES_PER_S))


VertexSource = Callable[[], ArrayLike]


class SheetRecorder:
    """Records the sheet's vertices every ``every`` control periods into ``directory``."""

    def __init__(
        self,
        directory: Path,
        vertices: VertexSource,
        faces: ArrayLike,
        *,
        every: int = DEFAULT_EVERY,
        flush_interval_s: float = DEFAULT_FLUSH_INTERVAL_S,
        clock: Clock = time.monotonic,
    ) -> None:
        if not (isinstance(every, int) and every >= 1):
            raise RunFolderError(f"the sheet is recorded every N >= 1 periods, got {every!r}")
        self.directory = directory
        self.every = every
        self.flush_interval_s = check_flush_interval(flush_interval_s)
        self._source = vertices
        self._faces = np.asarray(faces, dtype=np.int32)
        if self._faces.ndim != 2 or self._faces.shape[1] != 3:
            raise RunFolderError(f"sheet faces must be (F, 3), got shape {self._faces.shape}")
        self._clock = clock
        self._last_flush = clock()
        self._steps = 0
        self._times: list[float] = []
        self._frames: list[NDArray[np.float32]] = []
        self._n_parts = 0
        self._n_samples = 0
        self._closed = False
        self._unsampled: float | None = None
        """The time of the latest step when it was not sampled (see :meth:`close`)."""
        self.last_write_s = 0.0
        """Seconds the last part took to write (the benchmark reads it)."""
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise RunFolderError(f"cannot create {directory}: {err.strerror}") from None

    @property
    def samples_written(self) -> int:
        """Meshes taken so far (buffered ones included)."""
        return self._n_samples

    @property
    def parts_written(self) -> int:
        return self._n_parts

    def record_step(self, step: StepRecord) -> None:
        if self._closed:
            raise RunFolderError(f"sheet recorder for {self.directory} is closed")
        index = self._steps
        self._steps += 1
        if index % self.every:
            self._unsampled = float(step.observation.time_s)
            return
        self._unsampled = None
        self._sample(float(step.observation.time_s))

    def _sample(self, time_s: float) -> None:
        vertices = np.asarray(self._source(), dtype=np.float32)
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise RunFolderError(f"sheet vertices must be (V, 3), got shape {vertices.shape}")
        if self._n_samples == 0:
            self._write_faces(vertices.shape[0])
        self._times.append(time_s)
        self._frames.append(vertices)
        self._n_samples += 1
        if self._clock() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def record_event(self, event: Event, source: str | None) -> None:
        return None

    def _write_faces(self, n_vertices: int) -> None:
        if self._faces.size and (self._faces.min() < 0 or self._faces.max() >= n_vertices):
            raise RunFolderError(f"sheet faces name vertices outside 0..{n_vertices - 1}")
        buffer = io.BytesIO()
        np.save(buffer, self._faces)
        write_atomic(self.directory / FACES_FILE, buffer.getvalue())

    def flush(self) -> None:
        """Write the buffered meshes as a new part now (nothing if none are buffered)."""
        start = self._clock()
        self._last_flush = start
        if not self._frames:
            return
        buffer = io.BytesIO()
        np.savez(
            buffer,
            time_s=np.asarray(self._times, dtype=np.float64),
            vertices=np.stack(self._frames),
        )
        write_atomic(self.directory / f"part-{self._n_parts:05d}.npz", buffer.getvalue())
        self.last_write_s = max(0.0, self._clock() - start)
        self._n_parts += 1
        self._times = []
        self._frames = []

    def close(self) -> None:
        """Take the last step's mesh if it fell between two samples (the platform has not
        moved since), write what is buffered; further steps raise."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._unsampled is not None:
                self._sample(self._unsampled)
        finally:
            self.flush()

    def __enter__(self) -> SheetRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


# ---------------------------------------------------------------------- reader
@dataclass(frozen=True)
class RecordedSheet:
    """The meshes a run recorded: their times, vertices and the triangles."""

    time_s: NDArray[np.float64]
    """(S,) increasing."""
    vertices: NDArray[np.float32]
    """(S, V, 3) absolute positions, metres."""
    faces: NDArray[np.int64]
    """(F, 3)."""


def read_sheet(run_dir: str | os.PathLike[str]) -> RecordedSheet | None:
    """The recorded meshes of a run, or None where it recorded none (no ``sheet/`` parts)."""
    folder = run_path(run_dir) / SHEET_DIR
    parts = sorted(folder.glob(SHEET_PART_PATTERN))
    if not parts:
        return None
    faces_path = folder / FACES_FILE
    try:
        faces = np.asarray(np.load(faces_path, allow_pickle=False), dtype=np.int64)
    except (OSError, ValueError) as err:
        raise RunFolderError(f"cannot read {faces_path}: {one_line(str(err))}") from None
    times: list[NDArray[np.float64]] = []
    frames: list[NDArray[np.float32]] = []
    for part in parts:
        try:
            with np.load(part, allow_pickle=False) as data:
                times.append(np.asarray(data["time_s"], dtype=np.float64).reshape(-1))
                frames.append(np.asarray(data["vertices"], dtype=np.float32))
        except (OSError, ValueError, KeyError) as err:
            raise RunFolderError(f"cannot read sheet part {part}: {one_line(str(err))}") from None
    return _checked(folder, faces, times, frames)


def _checked(
    folder: Path,
    faces: NDArray[np.int64],
    times: list[NDArray[np.float64]],
    frames: list[NDArray[np.float32]],
) -> RecordedSheet:
    shapes = {f.shape[1:] for f in frames}
    if len(shapes) != 1 or any(f.ndim != 3 or f.shape[2] != 3 for f in frames):
        raise RunFolderError(f"sheet parts in {folder} do not share one (V, 3) vertex shape")
    if any(t.size != f.shape[0] for t, f in zip(times, frames, strict=True)):
        raise RunFolderError(f"a sheet part in {folder} has times and meshes of unequal count")
    n_vertices = frames[0].shape[1]
    if faces.ndim != 2 or faces.shape[1] != 3 or (faces.size and faces.max() >= n_vertices):
        raise RunFolderError(f"{folder / FACES_FILE} does not fit meshes of {n_vertices} vertices")
    time_s = np.concatenate(times)
    if np.any(np.diff(time_s) <= 0):
        raise RunFolderError(f"sheet parts in {folder} are not in increasing time order")
    return RecordedSheet(time_s, np.concatenate(frames), faces)

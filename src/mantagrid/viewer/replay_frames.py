"""A run folder as what the viewer draws: a :class:`SceneSetup` and one frame per row.

:func:`load_replay` reads ``config.yaml`` (the grid, pitch and rest height from its
``platform`` block, or an experiment trial's ``grid``; the objects and targets), the
trajectory (one :class:`ViewerFrame` per row: time, commanded = ``applied.a{i}``, measured =
``meas.a{i}``, the object poses and their validity), ``events.jsonl`` (each event on the
frame whose period ``(t_prev, t]`` contains it; the routes from the ``route`` events),
``metadata.json`` (the status) and ``summary.json`` (the outcome), and the sheet: the
recorded mesh (``sheet/``, :mod:`mantagrid.recording.sheet`), linear between the two
samples around a frame, or the sheet rebuilt from the measured heights
(:mod:`~mantagrid.viewer.sheet_rebuild`) where none was recorded.

A folder that was interrupted or crashed (status ``interrupted: ...``, ``failed: ...`` or a
``running`` never closed, trailing parts missing) is shown as far as it goes, and
:attr:`Replay.notes` says so. What cannot be replayed (not a run folder, no trajectory,
an unreadable part, a config that does not fit the trajectory) is a :class:`RunFolderError`.

No viser here: the replay server (``viewer/replay.py``) draws these frames.
"""

from __future__ import annotations

import bisect
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mantagrid.configuration import read_yaml
from mantagrid.errors import ConfigError, RunFolderError
from mantagrid.events import Event
from mantagrid.recording import actuator_array, read_events, read_metadata, read_trajectory
from mantagrid.recording.sheet import RecordedSheet, read_sheet
from mantagrid.recording.trajectory import object_names
from mantagrid.viewer.frames import ObjectPose, SceneSetup, SheetFrame, ViewerFrame
from mantagrid.viewer.replay_setup import scene_setup
from mantagrid.viewer.sheet_rebuild import SheetRebuild, rebuild_params

FloatArray = NDArray[np.float64]

TIME_TOLERANCE_S = 1e-6
"""An event this close after a frame's time still belongs to that frame (float sums)."""

HOLD_FACTOR = 1.5
"""Between two recorded meshes a frame's sheet is interpolated linearly; after the last one
it is held for at most this many sampling intervals, and later frames (a run whose sheet
parts end before its trajectory) are rebuilt instead."""


@dataclass(frozen=True)
class _Track:
    position: FloatArray
    quaternion: FloatArray
    valid: NDArray[np.bool_]


class Replay:
    """A run folder ready to draw: ``setup``, ``len(replay)`` frames, the run's events,
    status, summary and notes."""

    def __init__(
        self,
        run_dir: Path,
        setup: SceneSetup,
        table: Any,
        events: Sequence[Event],
        *,
        status: str,
        summary: Mapping[str, Any] | None,
        notes: Sequence[str],
        sheet: RecordedSheet | None,
        rebuild: SheetRebuild,
    ) -> None:
        self.run_dir = run_dir
        self.setup = setup
        self.status = status
        self.summary = summary
        self.notes = tuple(notes)
        self.events = tuple(events)
        self.times = np.asarray(table.column("time_s").to_numpy(), dtype=np.float64)
        self.commanded = actuator_array(table, "applied")
        self.measured = actuator_array(table, "meas")
        self._tracks = {name: _track(table, name) for name in object_names(table)}
        self._sheet = sheet
        self._rebuild = rebuild
        self._frame_events = _place_events(self.times, self.events)

    def __len__(self) -> int:
        return int(self.times.size)

    @property
    def duration_s(self) -> float:
        return float(self.times[-1]) if self.times.size else 0.0

    @property
    def sheet_source(self) -> str:
        """``recorded`` (a mesh was recorded; frames past its last sample are rebuilt on its
        points) or ``reconstructed`` (rebuilt from the measured heights throughout)."""
        return "recorded" if self._sheet is not None else "reconstructed"

    def index_at(self, time_s: float) -> int:
        """The frame whose period contains ``time_s`` (the first or last outside the run)."""
        i = int(np.searchsorted(self.times, time_s - TIME_TOLERANCE_S, side="left"))
        return min(max(i, 0), len(self) - 1)

    def frame(self, index: int) -> ViewerFrame:
        """Frame ``index`` (0 .. len - 1; negative counts from the end)."""
        n = len(self)
        if not -n <= index < n:
            raise IndexError(f"frame {index} of a replay with {n} frames")
        i = index % n
        objects = {
            name: ObjectPose(tr.position[i], tr.quaternion[i], bool(tr.valid[i]))
            for name, tr in self._tracks.items()
        }
        return ViewerFrame(
            time_s=float(self.times[i]),
            commanded=self.commanded[i],
            measured=self.measured[i],
            objects=objects,
            sheet=self._sheet_at(i),
            events=self._frame_events[i],
        )

    def events_before(self, index: int) -> list[Event]:
        """The events of the frames before frame ``index``, in order."""
        return [e for placed in self._frame_events[:index] for e in placed]

    def position(self, index: int, name: str) -> FloatArray | None:
        """Object ``name``'s position in frame ``index``, None where it was not tracked."""
        track = self._tracks[name]
        return track.position[index] if track.valid[index] else None

    def _sheet_at(self, i: int) -> SheetFrame:
        sheet = self._sheet
        if sheet is not None:
            vertices = _interpolated(sheet, float(self.times[i]), hold_limit_s(sheet))
            if vertices is not None:
                return SheetFrame(vertices, "recorded")
        return SheetFrame(self._rebuild.vertices(self.measured[i]), "reconstructed")


def hold_limit_s(sheet: RecordedSheet) -> float:
    """How long after its last sample a recorded mesh is held (see :data:`HOLD_FACTOR`)."""
    if sheet.time_s.size < 2:
        return float("inf")
    return HOLD_FACTOR * float(np.median(np.diff(sheet.time_s))) + TIME_TOLERANCE_S


def _interpolated(sheet: RecordedSheet, t: float, hold_s: float) -> FloatArray | None:
    """The recorded mesh at ``t``: linear between the two samples around it, the sample
    itself at its time, the last one held up to ``hold_s`` after it; None outside."""
    times = sheet.time_s
    k = int(np.searchsorted(times, t + TIME_TOLERANCE_S, side="right")) - 1
    if k < 0:
        return None
    before = np.asarray(sheet.vertices[k], dtype=np.float64)
    if k + 1 < times.size:
        w = (t - times[k]) / (times[k + 1] - times[k])
        if w <= TIME_TOLERANCE_S:
            return before
        after = np.asarray(sheet.vertices[k + 1], dtype=np.float64)
        mixed: FloatArray = (1.0 - w) * before + w * after
        return mixed
    return before if t - times[k] <= hold_s else None


def _track(table: Any, name: str) -> _Track:
    def col(suffix: str) -> FloatArray:
        return np.asarray(table.column(f"{name}.{suffix}").to_numpy(), dtype=np.float64)

    position = np.column_stack([col("x"), col("y"), col("z")])
    quaternion = np.column_stack([col("qw"), col("qx"), col("qy"), col("qz")])
    valid = np.asarray(table.column(f"{name}.valid").to_numpy(zero_copy_only=False), dtype=bool)
    return _Track(position, quaternion, valid)


def _place_events(times: FloatArray, events: Sequence[Event]) -> tuple[tuple[Event, ...], ...]:
    """Each timed event on the frame whose period ``(t_prev, t]`` holds it; an event before
    the first frame goes on the first, one after the last frame on none."""
    placed: list[list[Event]] = [[] for _ in range(times.size)]
    edges = list(times + TIME_TOLERANCE_S)
    for event in events:
        if not np.isfinite(event.time_s):
            continue
        i = bisect.bisect_left(edges, event.time_s)
        if i < len(placed):
            placed[i].append(event)
    return tuple(tuple(p) for p in placed)


def to_event(record: Mapping[str, Any]) -> Event:
    """An ``events.jsonl`` line as an :class:`Event` (an untimed one at NaN)."""
    data = {k: v for k, v in record.items() if k not in ("time_s", "kind", "message")}
    raw = record.get("time_s")
    time_s = float(raw) if isinstance(raw, (int, float)) else float("nan")
    return Event(time_s, str(record.get("kind", "")), str(record.get("message", "")), data)


# ---------------------------------------------------------------------- loading
def load_replay(run_dir: str | os.PathLike[str]) -> Replay:
    """The run folder ``run_dir`` as a :class:`Replay`; :class:`RunFolderError` if it cannot
    be replayed."""
    path = Path(run_dir)
    if not path.is_dir():
        raise RunFolderError(f"run folder {path} does not exist or is not a folder")
    if not (path / "config.yaml").is_file() or not (path / "metadata.json").is_file():
        raise RunFolderError(
            f"{path} is not a run folder (no config.yaml and metadata.json; "
            "give a folder that mantagrid demo, reach, run or an experiment wrote)"
        )
    config = _read_config(path)
    status = str(read_metadata(path).get("status", "unknown"))
    try:
        table = read_trajectory(path)
    except RunFolderError as err:
        raise RunFolderError(f"{err} (run status: {status})") from None
    if table.num_rows == 0:
        raise RunFolderError(f"run folder {path} has an empty trajectory (run status: {status})")
    events = [to_event(r) for r in read_events(path)] if (path / "events.jsonl").exists() else []
    summary = _read_summary(path)
    setup, notes = scene_setup(config, events, table)
    sheet = read_sheet(path)
    params, how = rebuild_params(_mapping(config.get("platform")))
    if sheet is not None:  # rebuilt on the mesh's own points past its last sample
        rebuild = SheetRebuild.on_points(
            setup.layout, setup.rest_height_m, params, sheet.vertices[0][:, :2], sheet.faces
        )
    else:
        rebuild = SheetRebuild(setup.layout, setup.rest_height_m, params)
        notes.append(f"no mesh recorded: the sheet is rebuilt from the measured heights ({how})")
    setup = _with_faces(setup, rebuild.faces)
    if sheet is not None and sheet.time_s[-1] + hold_limit_s(sheet) < _last_time(table):
        notes.append(
            f"the recorded mesh ends at t = {sheet.time_s[-1]:.1f} s; after it the sheet is "
            f"rebuilt from the measured heights ({how})"
        )
    notes = _status_notes(path, status, summary, table) + notes
    return Replay(
        path,
        setup,
        table,
        events,
        status=status,
        summary=summary,
        notes=notes,
        sheet=sheet,
        rebuild=rebuild,
    )


def _with_faces(setup: SceneSetup, faces: NDArray[np.int64]) -> SceneSetup:
    from dataclasses import replace

    return replace(setup, faces=np.asarray(faces, dtype=np.int64))


def _mapping(value: Any) -> Mapping[str, Any]:
    return value if isinstance(value, Mapping) else {}


def _read_config(path: Path) -> Mapping[str, Any]:
    try:
        config = read_yaml(path / "config.yaml", "run config")
    except ConfigError as err:
        raise RunFolderError(str(err)) from None
    if not isinstance(config, Mapping):
        raise RunFolderError(f"{path / 'config.yaml'} does not hold a mapping")
    return config


def _read_summary(path: Path) -> Mapping[str, Any] | None:
    target = path / "summary.json"
    if not target.exists():
        return None
    try:
        data = json.loads(target.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        raise RunFolderError(f"{target} is not readable JSON") from None
    return data if isinstance(data, Mapping) else None


def _status_notes(
    path: Path, status: str, summary: Mapping[str, Any] | None, table: Any
) -> list[str]:
    """What the page says about a run that did not finish."""
    notes: list[str] = []
    last = _last_time(table)
    shown = f"showing the {table.num_rows} recorded periods up to t = {last:.1f} s"
    if status.startswith(("interrupted", "failed")):
        notes.append(f"the run was {status}; {shown} (later ones may be missing)")
    elif status == "running":
        notes.append(f"the run never closed its folder (a crash or a kill); {shown}")
    elif status != "completed":
        notes.append(f"run status {status!r}; {shown}")
    if summary is None:
        notes.append("no summary.json: the run wrote no outcome")
    return notes


def _last_time(table: Any) -> float:
    return float(table.column("time_s")[table.num_rows - 1].as_py())

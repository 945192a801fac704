"""Recording runs: the run folder, its event log and trajectory, their readers, recorders.

- :mod:`~mantagrid.recording.folder`: :class:`RunFolder` (config, metadata, summary, files,
  status) and :func:`read_metadata`;
- :mod:`~mantagrid.recording.event_log`: :class:`EventLog` (``events.jsonl``) and
  :func:`read_events`;
- :mod:`~mantagrid.recording.trajectory`: :class:`TrajectoryWriter` (parquet parts, an
  injectable clock) and its readers;
- :mod:`~mantagrid.recording.recorder`: the :class:`Recorder` protocol the episode loop
  calls, :class:`RunRecorder` (into a run folder) and :class:`MemoryRecorder`;
- :mod:`~mantagrid.recording.sample`: :class:`StepSample`, a bounded, evenly thinned sample
  of the steps that a job's figures are drawn from.

Imports: numpy, pyyaml, pyarrow (only when a trajectory is written or read), and
``mantagrid.errors``, ``events``, ``control`` (request types) and ``platform.base``. Never
MuJoCo or hardware; nothing here imports ``runtime`` or above.
"""

from mantagrid.recording.event_log import EventLog, read_events
from mantagrid.recording.folder import RunFolder, read_metadata
from mantagrid.recording.metadata import git_sha, package_version
from mantagrid.recording.plain import to_plain
from mantagrid.recording.recorder import MemoryRecorder, Recorder, RunRecorder, StepRecord
from mantagrid.recording.sample import StepSample
from mantagrid.recording.trajectory import (
    ACTUATOR_PREFIXES,
    POSE_FIELDS,
    TrajectoryWriter,
    actuator_array,
    actuator_count,
    object_names,
    object_track,
    read_trajectory,
)

__all__ = [
    "ACTUATOR_PREFIXES",
    "POSE_FIELDS",
    "EventLog",
    "MemoryRecorder",
    "Recorder",
    "RunFolder",
    "RunRecorder",
    "StepRecord",
    "StepSample",
    "TrajectoryWriter",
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

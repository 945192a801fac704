"""A bounded, evenly thinned sample of a run's steps, kept in memory for its figures.

A run's figures need the time, each object's tracked xy and the measured actuator heights,
not every row: a figure a few inches wide shows at most some hundred points per line.
Reading them back from the trajectory costs time in proportion to the whole recording
(every part's footer names every column: 12 675 of them on a 64x64 grid), so a job keeps
this sample beside its :class:`~mantagrid.recording.RunRecorder` instead.

:class:`StepSample` keeps every ``stride``-th step, the stride doubling (and every other kept
step dropped) whenever more than ``capacity`` are kept; the first step and the latest one are
always in the sample, so it never holds more than ``capacity + 1`` steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mantagrid.errors import RunFolderError
from mantagrid.events import Event
from mantagrid.recording.recorder import StepRecord

DEFAULT_CAPACITY = 1000


@dataclass(frozen=True)
class _Row:
    index: int
    time_s: float
    xy: dict[str, tuple[float, float]]
    heights: NDArray[np.float64]


class StepSample:
    """A recorder that keeps at most ``capacity + 1`` evenly spread steps (first and latest
    included) of the objects' xy and the measured actuator heights."""

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        if capacity < 2:
            raise RunFolderError(f"a step sample needs a capacity of at least 2, got {capacity}")
        self.capacity = capacity
        self.stride = 1
        self._kept: list[_Row] = []
        self._latest: _Row | None = None
        self._seen = 0

    @property
    def steps_seen(self) -> int:
        return self._seen

    def record_step(self, step: StepRecord) -> None:
        obs = step.observation
        row = _Row(
            self._seen,
            float(obs.time_s),
            {
                name: (float(pose.position[0]), float(pose.position[1]))
                for name, pose in obs.objects.items()
            },
            np.array(obs.actuator_heights, dtype=np.float64),
        )
        self._seen += 1
        self._latest = row
        if row.index % self.stride:
            return
        self._kept.append(row)
        if len(self._kept) > self.capacity:
            self.stride *= 2
            self._kept = [r for r in self._kept if r.index % self.stride == 0]

    def record_event(self, event: Event, source: str | None) -> None:
        """Events are not sampled."""

    def _rows(self) -> list[_Row]:
        rows = list(self._kept)
        if self._latest is not None and (not rows or rows[-1].index != self._latest.index):
            rows.append(self._latest)
        return rows

    def indices(self) -> NDArray[np.int64]:
        """The step numbers (0 = the first step) in the sample, ascending."""
        return np.array([r.index for r in self._rows()], dtype=np.int64)

    def times(self) -> NDArray[np.float64]:
        return np.array([r.time_s for r in self._rows()], dtype=np.float64)

    def track(self, name: str) -> NDArray[np.float64]:
        """(N, 2) tracked xy of ``name`` (NaN where a step did not track it)."""
        nan = (float("nan"), float("nan"))
        return np.array([r.xy.get(name, nan) for r in self._rows()], dtype=np.float64).reshape(
            -1, 2
        )

    def heights(self) -> NDArray[np.float64]:
        """(N, n_actuators) measured actuator heights (metres)."""
        rows = self._rows()
        if not rows:
            return np.zeros((0, 0), dtype=np.float64)
        return np.vstack([r.heights for r in rows])

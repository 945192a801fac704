"""What an environment follows of one object from its tracked poses (pure).

* **Velocity** by finite differences of tracked poses: between the two latest valid poses
  with different frame timestamps (held while the tracker loses the object);
* **the executor's success rule** (:mod:`mantagrid.runtime.reach_program`): the object is
  within ``success.threshold_m`` of its target and its mean speed over the last three valid
  poses is below ``success.settle_speed_mps``, for ``success.settle_time_s`` in a row
  (counted in control periods, reset whenever either fails);
* **lost**: the platform reported it off the sheet or under it
  (:data:`~mantagrid.runtime.reach_config.LOST_EVENTS`), or its tracked position left the
  workspace, as the executor decides.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from mantagrid.layout import Layout
from mantagrid.platform.base import FloatArray, Observation
from mantagrid.runtime.reach_config import LOST_EVENTS, SuccessCriteria


@dataclass
class ObjectTrack:
    """One object's tracked state over an episode; :meth:`update` once per observation."""

    name: str
    target: tuple[float, float]
    success: SuccessCriteria
    period_s: float
    position: FloatArray = field(default_factory=lambda: np.zeros(3))
    velocity: FloatArray = field(default_factory=lambda: np.zeros(3))
    valid: bool = False
    settled_s: float = 0.0
    reached: bool = False
    lost: bool = False
    _last: tuple[float, FloatArray] | None = None
    _history: deque[tuple[float, float, float]] = field(default_factory=lambda: deque(maxlen=3))

    def update(self, obs: Observation, layout: Layout, *, first: bool = False) -> None:
        """Take in one observation (``first``: the reset's, which counts no settling)."""
        pose = obs.objects[self.name]
        self.position = np.asarray(pose.position, dtype=float).copy()
        self.valid = pose.valid
        if pose.valid:
            stamp = float(pose.timestamp_s)
            if self._last is not None and stamp > self._last[0]:
                self.velocity = (self.position - self._last[1]) / (stamp - self._last[0])
            if self._last is None or stamp > self._last[0]:
                self._last = (stamp, self.position.copy())
                self._history.append((stamp, float(self.position[0]), float(self.position[1])))
        for event in obs.events:
            if event.kind in LOST_EVENTS and event.data.get("object") == self.name:
                self.lost = True
        if layout.module_at(float(self.position[0]), float(self.position[1])) is None:
            self.lost = True
        if first or self.lost or self.reached:
            return
        if self.distance_m < self.success.threshold_m and (
            self.speed_mps < self.success.settle_speed_mps
        ):
            self.settled_s += self.period_s
        else:
            self.settled_s = 0.0
        # accumulated as the executor does (so 1 s of 0.1 s periods takes 11 of them)
        if self.settled_s >= self.success.settle_time_s:
            self.reached = True

    @property
    def distance_m(self) -> float:
        """Horizontal distance from the tracked position to the target."""
        return math.hypot(
            float(self.position[0]) - self.target[0], float(self.position[1]) - self.target[1]
        )

    @property
    def speed_mps(self) -> float:
        """Mean speed over the last three valid poses (infinite before two), the executor's."""
        if len(self._history) < 2:
            return math.inf
        t0, x0, y0 = self._history[0]
        t1, x1, y1 = self._history[-1]
        if t1 <= t0:
            return math.inf
        return math.hypot(x1 - x0, y1 - y0) / (t1 - t0)

    @property
    def outcome(self) -> str:
        """``reached``, ``lost`` or ``running``."""
        return "reached" if self.reached else "lost" if self.lost else "running"

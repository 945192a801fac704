"""A simulated motion-capture tracker shared by the simulated backends.

It samples the true object poses at a fixed rate (default 120 Hz, like OptiTrack), adds
optional Gaussian position noise and drops frames at random (a dropped object keeps its last
good pose, marked invalid, with that pose's timestamp), all from a seeded generator so runs
are repeatable. Backends call :meth:`SimulatedTracker.due` to know when the next frame is
taken and :meth:`SimulatedTracker.capture` to take it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from mantagrid.platform.base import FloatArray, TrackedPose


class TrackerConfig(BaseModel):
    """Settings of the simulated tracker."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    rate_hz: float = Field(120.0, gt=0.0, le=10_000.0, description="frames per second")
    noise_std_m: float = Field(0.0, ge=0.0, le=0.1, description="position noise, per axis")
    dropout_probability: float = Field(
        0.0, ge=0.0, le=1.0, description="chance that an object is missing from a frame"
    )


class SimulatedTracker:
    """Turns true poses into mocap-like frames at a fixed rate."""

    def __init__(self, config: TrackerConfig, names: Sequence[str], seed: int) -> None:
        self.config = config
        self.names = tuple(names)
        self.period_s = 1.0 / config.rate_hz
        self._rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x7AC4]))
        self._next_frame = 0
        self._latest: dict[str, TrackedPose] = {}
        self.frames_taken = 0
        self.dropouts = 0

    def next_time_s(self) -> float:
        """Time at which the next frame is due."""
        return self._next_frame * self.period_s

    def due(self, time_s: float) -> bool:
        return time_s + 1e-9 >= self.next_time_s()

    def capture(
        self, time_s: float, positions: Mapping[str, FloatArray], quats: Mapping[str, FloatArray]
    ) -> dict[str, TrackedPose]:
        """Take one frame of the given true poses (platform frame) at ``time_s``."""
        noise = self.config.noise_std_m
        drop = self.config.dropout_probability
        for name in self.names:
            lost = drop > 0.0 and bool(self._rng.random() < drop)
            if lost and name in self._latest:
                previous = self._latest[name]
                self._latest[name] = TrackedPose(
                    name, previous.position, previous.quaternion, False, previous.timestamp_s
                )
                self.dropouts += 1
                continue
            position = np.array(positions[name], dtype=float)
            if noise > 0.0:
                position = position + self._rng.normal(0.0, noise, size=3)
            quat = np.array(quats[name], dtype=float)
            norm = float(np.linalg.norm(quat))
            quat = quat / norm if norm > 0 and math.isfinite(norm) else np.array([1.0, 0, 0, 0])
            self._latest[name] = TrackedPose(name, position, quat, not lost, time_s)
            if lost:
                self.dropouts += 1
        self._next_frame += 1
        self.frames_taken += 1
        return dict(self._latest)

    def latest(self) -> dict[str, TrackedPose]:
        """The most recent frame (empty before the first capture)."""
        return dict(self._latest)

"""A simulated motion-capture tracker shared by the simulated backends.

It samples the true object poses at a fixed rate (default 120 Hz, like OptiTrack), adds
optional Gaussian position noise and drops frames at random (a dropped object keeps its last
good pose, marked invalid, with that pose's timestamp), all from a seeded generator so runs
are repeatable. Backends call :meth:`SimulatedTracker.due` to know when the next frame is
taken and :meth:`SimulatedTracker.capture` to take it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from pydantic import Field

from mantagrid.configuration import ConfigModel
from mantagrid.errors import PlatformError
from mantagrid.platform.base import FloatArray, TrackedPoses


class TrackerConfig(ConfigModel):
    """Settings of the simulated tracker."""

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
        self._index = {name: i for i, name in enumerate(self.names)}
        self.period_s = 1.0 / config.rate_hz
        self._rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x7AC4]))
        self._next_frame = 0
        n = len(self.names)
        self._position = np.zeros((n, 3))
        self._quaternion = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        self._stamp = np.zeros(n)
        self._valid = np.zeros(n, dtype=bool)
        self._seen = np.zeros(n, dtype=bool)
        self.frames_taken = 0
        self.dropouts = 0

    @property
    def next_frame_index(self) -> int:
        """How many frames were taken (or skipped) so far: the index of the next one."""
        return self._next_frame

    def next_time_s(self) -> float:
        """Time at which the next frame is due."""
        return self._next_frame * self.period_s

    def due(self, time_s: float) -> bool:
        return time_s + 1e-9 >= self.next_time_s()

    @property
    def uses_every_frame(self) -> bool:
        """Whether every frame changes what the tracker reports (noise or dropouts draw
        from the generator per frame); if not, only the last frame of a run of frames
        matters, and the earlier ones may be skipped (:meth:`skip`)."""
        return self.config.noise_std_m > 0.0 or self.config.dropout_probability > 0.0

    def skip(self, frames: int) -> None:
        """Count ``frames`` frames as taken without their poses, when a later frame of the
        same run overwrites them (only where :attr:`uses_every_frame` is false)."""
        if frames <= 0:
            return
        if self.uses_every_frame:
            raise PlatformError("tracker frames cannot be skipped with noise or dropouts")
        self._next_frame += frames
        self.frames_taken += frames

    def capture(
        self, time_s: float, positions: Mapping[str, FloatArray], quats: Mapping[str, FloatArray]
    ) -> TrackedPoses:
        """Take one frame of the given true poses (platform frame) at ``time_s``."""
        self.capture_arrays(
            time_s,
            np.array([positions[name] for name in self.names], dtype=float).reshape(-1, 3),
            np.array([quats[name] for name in self.names], dtype=float).reshape(-1, 4),
        )
        return self.latest()

    def capture_arrays(self, time_s: float, positions: FloatArray, quats: FloatArray) -> None:
        """Take one frame from (n, 3) positions and (n, 4) quaternions in ``names`` order.

        An object missing from the frame keeps its last good pose, marked invalid, with
        that pose's timestamp (in the very first frame it gets the true pose, invalid).
        """
        n = len(self.names)
        drop = self.config.dropout_probability
        if drop == 0.0 and self.config.noise_std_m == 0.0:  # the common case, kept cheap
            self._position[:] = positions
            norm = np.sqrt(np.einsum("ij,ij->i", quats, quats))[:, None]
            self._quaternion[:] = quats / np.where(norm > 0.0, norm, 1.0)
            self._stamp[:] = time_s
            self._valid[:] = True
            self._seen[:] = True
            self._next_frame += 1
            self.frames_taken += 1
            return
        lost = self._rng.random(n) < drop if drop > 0.0 else np.zeros(n, dtype=bool)
        update = ~lost | ~self._seen
        position = positions[update]
        noise = self.config.noise_std_m
        if noise > 0.0:
            position = position + self._rng.normal(0.0, noise, size=position.shape)
        quat = quats[update]
        norm = np.linalg.norm(quat, axis=1, keepdims=True)
        good = (norm > 0.0) & np.isfinite(norm)
        quat = np.where(good, quat / np.where(good, norm, 1.0), np.array([1.0, 0.0, 0.0, 0.0]))
        self._position[update] = position
        self._quaternion[update] = quat
        self._stamp[update] = time_s
        self._valid = ~lost
        self._seen[:] = True
        self.dropouts += int(np.count_nonzero(lost))
        self._next_frame += 1
        self.frames_taken += 1

    def latest(self) -> TrackedPoses:
        """The most recent frame (empty before the first capture)."""
        if not self.frames_taken:
            return TrackedPoses((), {}, np.zeros((0, 3)), np.zeros((0, 4)), (), ())
        # one copy of each array, and a row of it per object: the poses own their data (the
        # next frame does not change them) without a copy per object
        return TrackedPoses(
            self.names,
            self._index,
            self._position.copy(),
            self._quaternion.copy(),
            self._valid.tolist(),
            self._stamp.tolist(),
        )

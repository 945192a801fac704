"""Pose sources of the NatNet server emulator: callables ``t -> sequence of
RigidBodyPose`` (``t`` in seconds since the server started, mocap frame: Motive's Y up).
:class:`CircleTrajectory` is scripted; :class:`StaticPoses` repeats one frame;
:class:`PushedPoses` carries poses pushed from another thread (a simulation, a test)."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from mantagrid.errors import ConfigError
from mantagrid.mocap.natnet.protocol import RigidBodyDescription, RigidBodyPose

PoseSource = Callable[[float], Sequence[RigidBodyPose]]
"""``t`` (seconds since the server started) -> the rigid bodies of the frame at ``t``."""


def yaw_quaternion_y_up(yaw_rad: float) -> tuple[float, float, float, float]:
    """The (qx, qy, qz, qw) of a rotation by ``yaw_rad`` about Motive's up axis (+Y)."""
    return (0.0, math.sin(yaw_rad / 2.0), 0.0, math.cos(yaw_rad / 2.0))


@dataclass(frozen=True)
class CircleTrajectory:
    """Rigid bodies going round one horizontal circle (Motive frame, Y up), evenly spaced.

    Body ``k`` (id ``first_id + k``) is at angle ``2π (t / period_s + k / n_bodies)`` on a
    circle of ``radius_m`` about ``(center_x_m, center_z_m)`` at height ``height_m``,
    facing along its direction of travel.
    """

    n_bodies: int = 1
    radius_m: float = 0.2
    period_s: float = 4.0
    height_m: float = 0.75
    center_x_m: float = 0.0
    center_z_m: float = 0.0
    first_id: int = 1

    def __post_init__(self) -> None:
        if not 1 <= self.n_bodies <= 1000:
            raise ConfigError(f"n_bodies must be 1 to 1000, got {self.n_bodies}")
        if not (math.isfinite(self.period_s) and self.period_s > 0.0):
            raise ConfigError(f"period_s must be positive, got {self.period_s}")
        if not (math.isfinite(self.radius_m) and self.radius_m >= 0.0):
            raise ConfigError(f"radius_m must be >= 0, got {self.radius_m}")

    def __call__(self, t: float) -> list[RigidBodyPose]:
        poses = []
        for k in range(self.n_bodies):
            angle = 2.0 * math.pi * (t / self.period_s + k / self.n_bodies)
            x = self.center_x_m + self.radius_m * math.cos(angle)
            z = self.center_z_m + self.radius_m * math.sin(angle)
            # A yaw of h about +Y turns +x to (cos h, 0, -sin h): this one points +x along
            # the velocity (-sin angle, 0, cos angle).
            heading = -angle - math.pi / 2.0
            poses.append(
                RigidBodyPose(
                    self.first_id + k,
                    (x, self.height_m, z),
                    yaw_quaternion_y_up(heading),
                    True,
                    0.0002,
                )
            )
        return poses

    def descriptions(self) -> list[RigidBodyDescription]:
        """Model definitions for the bodies (named ``body1``, ``body2``, ...)."""
        return [
            RigidBodyDescription(f"body{self.first_id + k}", self.first_id + k)
            for k in range(self.n_bodies)
        ]


@dataclass(frozen=True)
class StaticPoses:
    """The same rigid bodies in every frame."""

    poses: tuple[RigidBodyPose, ...]

    def __call__(self, t: float) -> tuple[RigidBodyPose, ...]:
        return self.poses


class PushedPoses:
    """Poses pushed from another thread (a simulation, a test); thread-safe."""

    def __init__(self, poses: Sequence[RigidBodyPose] = ()) -> None:
        self._lock = threading.Lock()
        self._poses = tuple(poses)

    def push(self, poses: Sequence[RigidBodyPose]) -> None:
        """Replace the poses that the next frames carry."""
        snapshot = tuple(poses)
        with self._lock:
            self._poses = snapshot

    def __call__(self, t: float) -> tuple[RigidBodyPose, ...]:
        with self._lock:
            return self._poses

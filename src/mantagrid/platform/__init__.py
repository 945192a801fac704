"""The Platform seam and its backends (``sim`` needs the ``sim`` extra)."""

from mantagrid.platform.base import (
    ActuatorLimits,
    Observation,
    PlacedObject,
    Platform,
    PlatformEvent,
    Scene,
    TrackedPose,
)

__all__ = [
    "ActuatorLimits",
    "Observation",
    "PlacedObject",
    "Platform",
    "PlatformEvent",
    "Scene",
    "TrackedPose",
]

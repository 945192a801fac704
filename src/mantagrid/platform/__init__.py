"""The Platform seam and its backends.

``base`` (the contract), ``checks`` (a public checker of it), ``registry`` (backends by
name), ``mock`` (no MuJoCo), ``tracking`` (the simulated tracker), ``mujoco_base`` (what the
two MuJoCo backends share), and the adapters ``fabric`` and ``surface`` (need the ``sim``
extra) and ``hardware``. Imports the pure layers; MuJoCo only inside ``mujoco_base``,
``fabric`` and ``surface``; serial and mocap only through ``hardware``.
"""

from mantagrid.events import Event
from mantagrid.platform.base import (
    ActuatorLimits,
    Observation,
    PlacedObject,
    Platform,
    Scene,
    TrackedPose,
    TrackedPoses,
)

__all__ = [
    "ActuatorLimits",
    "Event",
    "Observation",
    "PlacedObject",
    "Platform",
    "Scene",
    "TrackedPose",
    "TrackedPoses",
]

"""The actuators' speed limit in simulation: the reference they follow slews so fast at most.

The real actuators are steppers under a proportional position loop (``firmware/PROTOCOL.md``,
"Behaviour": ``v = kp (target - position)``, ``kp`` = 15 /s, limited to ±150 mm/s and to
1 m/s²). Both simulated backends model that loop as a first-order lag of time constant
``tau`` (0.05 s) with no speed limit: a step of ``h`` starts at ``h / tau``, so a pass's
0.32 m swing of one actuator starts at 6.4 m/s, and the cloth at a rising boundary can throw
a resting object up (``docs/fabric.md``, "Thrown at the hand-over").

With a limit ``v`` the reference that the lag follows moves towards the command by at most
``v * dt`` per physics step. A first-order lag of a reference that moves no faster than
``v`` moves no faster than ``v`` either (from rest), so the actuator's speed is bounded by
``v``, and a step small enough (under ``v * tau``) is still nearly the plain lag. The
firmware's acceleration limit is not modelled. Pure numpy: both backends use it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from mantagrid.errors import ConfigError

FloatArray = NDArray[np.float64]


class SpeedLimitedReference:
    """The reference of each actuator's lag, slewing towards its command at ``max_speed``."""

    def __init__(self, n_actuators: int, max_speed_m_s: float, timestep_s: float) -> None:
        if not (math.isfinite(max_speed_m_s) and max_speed_m_s > 0.0):
            raise ConfigError(
                f"actuator speed limit {max_speed_m_s!r} m/s must be positive and finite"
            )
        if not (math.isfinite(timestep_s) and timestep_s > 0.0):
            raise ConfigError(f"timestep {timestep_s!r} s must be positive")
        self.max_speed_m_s = float(max_speed_m_s)
        self.max_step_m = self.max_speed_m_s * timestep_s
        self.reference = np.zeros(n_actuators)

    def reset(self, heights: FloatArray) -> None:
        """Start from actuators at rest at ``heights``."""
        self.reference = np.array(heights, dtype=np.float64)

    def advance(self, command: FloatArray) -> FloatArray:
        """The reference after one more physics step towards ``command`` (a view kept by
        this object: copy it to keep it)."""
        step = np.clip(command - self.reference, -self.max_step_m, self.max_step_m)
        self.reference += step
        return self.reference

    def path(self, command: FloatArray, steps: int) -> FloatArray:
        """(steps, actuators): the reference after each of the next ``steps`` steps towards
        a ``command`` held for all of them (the state ends at the last)."""
        distance = np.asarray(command, dtype=np.float64) - self.reference
        travelled = np.minimum(
            np.abs(distance)[None, :], self.max_step_m * np.arange(1, steps + 1)[:, None]
        )
        out: FloatArray = self.reference[None, :] + np.sign(distance)[None, :] * travelled
        self.reference = out[-1].copy()
        return out


def lag_path(heights: FloatArray, references: FloatArray, alpha: float) -> FloatArray:
    """(steps, actuators): a first-order lag (``h += alpha (r - h)`` per step) from
    ``heights`` following the per-step ``references``."""
    out = np.empty_like(references)
    h = np.array(heights, dtype=np.float64)
    for j in range(references.shape[0]):
        h += alpha * (references[j] - h)
        out[j] = h
    return out

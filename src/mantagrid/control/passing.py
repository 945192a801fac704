"""The paper's passing rule (Algorithm 1, centre direction), as pure functions.

To pass an object from module ``src`` to an edge-adjacent module ``dst``: raise the actuators
of ``src`` that are not shared with ``dst`` by ``h_raise``, lower the remaining four (the two
shared ones and the two of ``dst`` not shared with ``src``) by ``h_raise``, hold for
``t_raise``, then level the surface and let the object settle for ``t_settle``. Actuators of
other modules stay level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mantagrid.errors import ConfigError, LayoutError
from mantagrid.layout import Layout


@dataclass(frozen=True)
class PassingSchedule:
    """Timing of one open-loop ("timed") transfer."""

    h_raise_m: float
    t_raise_s: float
    t_settle_s: float = 2.0

    def __post_init__(self) -> None:
        for name, value, low, high in (
            ("h_raise_m", self.h_raise_m, 0.0, 1.0),
            ("t_raise_s", self.t_raise_s, 0.0, 30.0),
            ("t_settle_s", self.t_settle_s, 0.0, 60.0),
        ):
            if not (math.isfinite(value) and low <= value <= high) or (
                name != "t_settle_s" and value == 0.0
            ):
                raise ConfigError(f"passing {name}={value!r} out of range ({low}, {high}]")


def passing_commands(
    layout: Layout, src: int, dst: int, h_raise_m: float, base: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Actuator commands (metres from rest) that tilt ``src`` down towards ``dst``.

    ``base`` gives the commands of the actuators outside both modules (default level).
    """
    if not layout.are_edge_adjacent(src, dst):
        raise LayoutError(
            f"cannot pass from M{src} to M{dst}: passing needs edge-adjacent modules "
            f"(neighbours of M{src}: {', '.join(f'M{m}' for m in layout.edge_neighbours(src))})"
        )
    commands = np.zeros(layout.n_actuators) if base is None else np.array(base, dtype=float)
    for actuator in layout.exclusive_actuators(src, dst):
        commands[actuator] = h_raise_m
    for actuator in layout.shared_actuators(src, dst):
        commands[actuator] = -h_raise_m
    for actuator in layout.exclusive_actuators(dst, src):
        commands[actuator] = -h_raise_m
    return commands


# Timed schedules that stop each object inside the destination module on the default fabric
# model (2x2, MuJoCo 4.0.0), found by a sweep of h_raise x t_raise (docs/architecture.md,
# "Passing schedules"). Open-loop passing is fragile: they are per object, and other fabric
# settings need other values. Objects without an entry use the sphere's.
TIMED_SCHEDULES: dict[str, PassingSchedule] = {
    "sphere": PassingSchedule(h_raise_m=0.05, t_raise_s=0.9, t_settle_s=3.0),
    "puck": PassingSchedule(h_raise_m=0.1, t_raise_s=0.9, t_settle_s=2.0),
    "cube": PassingSchedule(h_raise_m=0.15, t_raise_s=0.8, t_settle_s=2.0),
}


def timed_schedule_for(object_name: str) -> PassingSchedule:
    """The timed passing schedule for a catalogue object (the sphere's for unknown ones)."""
    return TIMED_SCHEDULES.get(object_name, TIMED_SCHEDULES["sphere"])

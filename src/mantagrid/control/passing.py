"""The paper's passing primitive (Algorithm 1), as pure functions.

To pass an object from module ``src`` to an edge-adjacent module ``dst``: raise the actuators
of ``src`` that are not shared with ``dst`` by ``h_raise``, lower the remaining four (the two
shared ones and the two of ``dst`` not shared with ``src``) by ``h_raise``, hold for
``t_raise``, then level the surface and let the object settle for ``t_settle``. Actuators of
other modules stay level.

Direction (where along the shared edge the object crosses), relative to the direction of
travel:

* ``center``: both shared actuators are lowered equally; the object crosses mid-edge.
* ``left``: the shared actuator on the traveller's *right* is raised (to ``side_raise_m``)
  while the one on the left stays lowered, so the object crosses nearer the *left* one.
* ``right``: the mirror image.

On the paper's anticlockwise square M0→M2→M3→M1 the central actuator A4 is always on the
traveller's left, so ``left`` crosses near A4 (the paper's *small* square, made by raising
the *outer* actuator) and ``right`` crosses far from A4 (the *large* square, made by raising
A4), as §IV-B reports. (The wording of Algorithm 1, "left: raise the inner shared actuator",
contradicts §IV-B and the figure caption; we follow the geometry of §IV-B.)

Retries: when an attempt leaves the object in ``src``, :func:`escalate` grows ``h_raise`` and
``t_raise`` by fixed factors, capped at the stroke and at ``t_raise_max_s``; a
:class:`RetryPolicy` bounds the number of retries.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from mantagrid.configuration import ConfigModel
from mantagrid.errors import ConfigError, LayoutError
from mantagrid.layout import Layout


class PassingSchedule(ConfigModel):
    """Timing of one open-loop ("timed") transfer."""

    h_raise_m: float = Field(gt=0.0, le=1.0, description="how far the slope is raised (m)")
    t_raise_s: float = Field(gt=0.0, le=30.0, description="how long it is held (s)")
    t_settle_s: float = Field(2.0, ge=0.0, le=60.0, description="level hold afterwards (s)")


PassDirection = Literal["center", "left", "right"]
PASS_DIRECTIONS: tuple[PassDirection, ...] = ("center", "left", "right")


def _check_pair(layout: Layout, src: int, dst: int) -> None:
    if not layout.are_edge_adjacent(src, dst):
        raise LayoutError(
            f"cannot pass from M{src} to M{dst}: passing needs edge-adjacent modules "
            f"(neighbours of M{src}: {', '.join(f'M{m}' for m in layout.edge_neighbours(src))})"
        )


def shared_left_right(layout: Layout, src: int, dst: int) -> tuple[int, int]:
    """The two shared actuators of ``src`` and ``dst`` as (left, right) of the travel."""
    _check_pair(layout, src, dst)
    dx, dy = layout.direction(src, dst)
    left_x, left_y = -dy, dx  # the travel direction turned +90° (counter-clockwise)
    a, b = layout.shared_actuators(src, dst)
    ax, ay = layout.actuator_xy(a)
    bx, by = layout.actuator_xy(b)
    return (a, b) if (ax - bx) * left_x + (ay - by) * left_y > 0 else (b, a)


@dataclass(frozen=True)
class PassingActuators:
    """Which actuators a pass raises and lowers (the paper's GetActuatorsToRaise)."""

    raised: tuple[int, ...]
    """Exclusive actuators of ``src``, and for left/right passing one shared actuator."""
    lowered: tuple[int, ...]
    """The other shared actuator(s) and the exclusive actuators of ``dst``."""
    side_raised: int | None
    """The shared actuator raised for left/right passing (None for center)."""


def actuators_to_raise(
    layout: Layout, src: int, dst: int, direction: PassDirection = "center"
) -> PassingActuators:
    """The actuators a pass from ``src`` to ``dst`` raises and lowers, for a direction."""
    left, right = shared_left_right(layout, src, dst)
    exclusive_src = layout.exclusive_actuators(src, dst)
    exclusive_dst = layout.exclusive_actuators(dst, src)
    if direction == "center":
        return PassingActuators(exclusive_src, (left, right, *exclusive_dst), None)
    if direction == "left":
        return PassingActuators((*exclusive_src, right), (left, *exclusive_dst), right)
    if direction == "right":
        return PassingActuators((*exclusive_src, left), (right, *exclusive_dst), left)
    raise ConfigError(f"unknown passing direction {direction!r}; use center, left or right")


def directional_passing_commands(
    layout: Layout,
    src: int,
    dst: int,
    h_raise_m: float,
    direction: PassDirection = "center",
    side_raise_m: float | None = None,
    base: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Commands for a pass in a direction: raised +h, lowered −h, the side actuator at
    ``side_raise_m`` (default ``h_raise_m``); ``base`` for every other actuator."""
    acts = actuators_to_raise(layout, src, dst, direction)
    commands = np.zeros(layout.n_actuators) if base is None else np.array(base, dtype=float)
    for actuator in acts.raised:
        commands[actuator] = h_raise_m
    for actuator in acts.lowered:
        commands[actuator] = -h_raise_m
    if acts.side_raised is not None:
        commands[acts.side_raised] = h_raise_m if side_raise_m is None else side_raise_m
    return commands


def passing_commands(
    layout: Layout, src: int, dst: int, h_raise_m: float, base: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Actuator commands (metres from rest) that tilt ``src`` down towards ``dst``.

    ``base`` gives the commands of the actuators outside both modules (default level).
    """
    return directional_passing_commands(layout, src, dst, h_raise_m, "center", base=base)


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


class RetryPolicy(ConfigModel):
    """How a failed pass is retried: bounded count, multiplicative growth, caps."""

    max_retries: int = Field(3, ge=0, le=20)
    h_growth: float = Field(1.3, ge=1.0, le=10.0, description=">= 1: a retry never weakens")
    t_growth: float = Field(1.25, ge=1.0, le=10.0)
    h_max_m: float = Field(0.2, gt=0.0, le=1.0)
    t_raise_max_s: float = Field(3.0, gt=0.0, le=30.0)


def escalate(schedule: PassingSchedule, policy: RetryPolicy) -> PassingSchedule:
    """The schedule of the next attempt: ``h_raise`` and ``t_raise`` grown, then capped."""
    return schedule.model_copy(
        update={
            "h_raise_m": min(schedule.h_raise_m * policy.h_growth, policy.h_max_m),
            "t_raise_s": min(schedule.t_raise_s * policy.t_growth, policy.t_raise_max_s),
        }
    )


def retry_schedules(schedule: PassingSchedule, policy: RetryPolicy) -> list[PassingSchedule]:
    """Every attempt's schedule: the first and at most ``policy.max_retries`` escalations."""
    schedules = [schedule]
    for _ in range(policy.max_retries):
        schedules.append(escalate(schedules[-1], policy))
    return schedules

"""The main job: pass one object along a route of modules by the paper's passing rule.

Open loop, like the paper's timed phases: for each hop raise the actuators of the current
module not shared with the next one, lower the rest, hold ``t_raise``, then level the surface
and let the object settle for ``t_settle``; then read the tracker to see which module it is in.
Any :class:`~mantagrid.platform.base.Platform` runs it; every control step is logged to a run
folder when a :class:`~mantagrid.logs.RunWriter` is given.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import numpy as np

from mantagrid.control.passing import PassingSchedule, passing_commands
from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.logs import RunWriter
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene

StepCallback = Callable[[Observation, str], None]
"""Called after every control step with the observation and the phase name."""


@dataclass(frozen=True)
class HopResult:
    src: int
    dst: int
    module_after: int | None
    time_s: float

    @property
    def reached(self) -> bool:
        return self.module_after == self.dst


@dataclass(frozen=True)
class PassingRunResult:
    object_name: str
    route: tuple[int, ...]
    hops: tuple[HopResult, ...]
    modules_visited: tuple[int, ...]
    final_position: tuple[float, float, float]
    final_valid: bool
    time_s: float
    events: tuple[dict[str, Any], ...] = field(default_factory=tuple)

    @property
    def success(self) -> bool:
        return all(hop.reached for hop in self.hops)

    def to_dict(self) -> dict[str, Any]:
        return {
            "object": self.object_name,
            "route": list(self.route),
            "success": self.success,
            "modules_visited": list(self.modules_visited),
            "final_position_m": list(self.final_position),
            "final_tracked": self.final_valid,
            "time_s": self.time_s,
            "hops": [
                {"from": h.src, "to": h.dst, "reached": h.reached, "module_after": h.module_after}
                for h in self.hops
            ],
            "events": list(self.events),
        }


def default_route(layout: Layout) -> tuple[int, ...]:
    """M0, its right neighbour, then the module below that (M0 -> M1 -> M3 on 2x2)."""
    if layout.rows < 2 or layout.cols < 2:
        raise ConfigError(
            f"the demo route needs at least a 2x2 grid (right, then down), got {layout.grid}"
        )
    return (0, 1, 1 + layout.cols)


def check_route(layout: Layout, route: Sequence[int]) -> tuple[int, ...]:
    """A route is at least two modules, each edge-adjacent to the one before."""
    if len(route) < 2:
        raise ConfigError("a route needs at least two modules")
    for module in route:
        layout.module_rc(module)  # raises for an unknown module
    for src, dst in pairwise(route):
        if not layout.are_edge_adjacent(src, dst):
            raise ConfigError(f"route step M{src} -> M{dst} is not between edge-adjacent modules")
    return tuple(int(m) for m in route)


def run_passing(
    platform: Platform,
    obj: ObjectSpec,
    route: Sequence[int],
    schedule: PassingSchedule,
    *,
    seed: int = 0,
    writer: RunWriter | None = None,
    on_step: StepCallback | None = None,
) -> PassingRunResult:
    """Pass ``obj`` from the centre of ``route[0]`` along the route; return what happened."""
    layout = platform.layout
    route = check_route(layout, route)
    period = platform.control_period_s
    n_raise = max(1, int(round(schedule.t_raise_s / period)))
    n_settle = max(0, int(round(schedule.t_settle_s / period)))
    start = layout.module_center(route[0])
    observation = platform.reset(Scene((PlacedObject(obj, *start),), seed=seed))
    visited = [route[0]]
    events: list[dict[str, Any]] = []

    def step(commands: np.ndarray, phase: str) -> Observation:
        obs = platform.apply(commands)
        if writer is not None:
            writer.log_step(obs, commands)
        for event in obs.events:
            if event.kind != "command_clamped":
                events.append(event.to_dict())
        pose = obs.objects[obj.name]
        if pose.valid:
            module = layout.module_at(*pose.xy)
            if module is not None and module != visited[-1]:
                visited.append(module)
        if on_step is not None:
            on_step(obs, phase)
        return obs

    if writer is not None:
        writer.log_step(observation, observation.applied_commands)
    hops = []
    for src, dst in pairwise(route):
        if writer is not None:
            writer.log_event("hop_start", f"passing M{src} -> M{dst}", src=src, dst=dst)
        tilt = passing_commands(layout, src, dst, schedule.h_raise_m)
        for _ in range(n_raise):
            observation = step(tilt, f"M{src}->M{dst} raise")
        level = platform.level()
        for _ in range(n_settle):
            observation = step(level, f"M{src}->M{dst} settle")
        pose = observation.objects[obj.name]
        module_after = layout.module_at(*pose.xy) if pose.valid else None
        hop = HopResult(src, dst, module_after, observation.time_s)
        hops.append(hop)
        if writer is not None:
            writer.log_event(
                "hop_end",
                f"M{src} -> M{dst}: object in "
                f"{'M' + str(module_after) if module_after is not None else 'no module'}",
                src=src,
                dst=dst,
                reached=hop.reached,
                module_after=module_after,
            )
        if not hop.reached:
            break
    pose = observation.objects[obj.name]
    final = tuple(float(v) for v in pose.position)
    return PassingRunResult(
        object_name=obj.name,
        route=route,
        hops=tuple(hops),
        modules_visited=tuple(visited),
        final_position=(final[0], final[1], final[2]),
        final_valid=pose.valid and all(math.isfinite(v) for v in final),
        time_s=observation.time_s,
        events=tuple(events),
    )


def steps_for(route: Sequence[int], schedule: PassingSchedule, period_s: float) -> int:
    """Number of control steps a full run takes (for progress bars)."""
    per_hop = max(1, int(round(schedule.t_raise_s / period_s))) + max(
        0, int(round(schedule.t_settle_s / period_s))
    )
    return per_hop * (len(route) - 1)

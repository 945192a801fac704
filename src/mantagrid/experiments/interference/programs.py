"""The active programs of the interference scenarios (run by the episode loop)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from mantagrid.control.passing import PassingSchedule, directional_passing_commands
from mantagrid.control.position import gains_for
from mantagrid.events import Event
from mantagrid.experiments.interference.scenarios import (
    ACTIVE_OBJECT,
    MAX_SIM_S,
    PLACEMENT_JITTER_M,
    RAMP_S,
    STILL_S,
    ActiveTask,
)
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import Observation
from mantagrid.runtime.programs import ProgramGenerator, request
from mantagrid.runtime.reach import ReachConfig, ReachProgram, ReachTask


def _slope(layout: Layout, task: ActiveTask, h: float) -> dict[int, float]:
    """The heights of a full pass: to ``task.dst``, or out of the grid along ``offset``."""
    if task.dst is not None:
        full = directional_passing_commands(layout, task.module, task.dst, h)
        involved = set(layout.actuators_of(task.module)) | set(layout.actuators_of(task.dst))
        return {a: float(full[a]) for a in sorted(involved)}
    cx, cy = layout.module_center(task.module)
    slope = {}
    for a in layout.actuators_of(task.module):
        ax, ay = layout.actuator_xy(a)
        behind = (ax - cx) * task.offset[0] + (ay - cy) * task.offset[1] < 0
        slope[a] = h if behind else -h
    return slope


def slope_program(
    layout: Layout,
    task: ActiveTask,
    schedule: PassingSchedule,
    period_s: float = 0.1,
    ramp_s: float = RAMP_S,
    name: str = "slope",
) -> ProgramGenerator:
    """An open-loop pass (Algorithm 1, "timed"), the same whatever the objects do: hold
    level 0.5 s, ramp the passing slope up over ``ramp_s``, hold it for ``t_raise``, ramp it
    down over ``ramp_s``, hold level for ``t_settle``.

    With ``task.dst`` the slope is the pass from ``task.module`` to ``dst`` (both modules
    commanded); without, it is a pass *out of the grid* in the unit step ``task.offset``: the
    module's trailing edge rises by ``h_raise`` and its leading edge falls by ``h_raise``."""
    slope = _slope(layout, task, schedule.h_raise_m)
    level = dict.fromkeys(slope, 0.0)
    ramp = max(1, round(ramp_s / period_s))
    module = task.module
    yield request(name, "hold", level, module)
    for _ in range(max(1, round(0.5 / period_s))):
        yield request(name, "settle", level, module)
    for k in range(1, ramp + 1):
        yield request(name, "pass", {a: v * k / ramp for a, v in slope.items()}, module)
    for _ in range(max(1, round(schedule.t_raise_s / period_s))):
        yield request(name, "pass", slope, module)
    for k in range(ramp - 1, -1, -1):
        yield request(name, "pass", {a: v * k / ramp for a, v in slope.items()}, module)
    for _ in range(max(1, round(schedule.t_settle_s / period_s))):
        yield request(name, "settle", level, module)
    return "passed"


def still_program(
    layout: Layout, module: int, period_s: float = 0.1, name: str = "still"
) -> ProgramGenerator:
    """Nothing happens: the active module held level for :data:`STILL_S` (the others are
    level too, by the strategy ``none``)."""
    level = dict.fromkeys(layout.actuators_of(module), 0.0)
    for _ in range(max(1, round(STILL_S / period_s)) + 1):
        yield request(name, "hold", level, module)
    return "still"


@dataclass
class ReachLegs:
    """Reach the ``targets`` one after the other; each leg is a fresh reach program that
    takes over the last observation (no idle step between legs). Ends at the first leg that
    fails; returns ``reached`` or that leg's outcome. Its events are its legs'."""

    layout: Layout
    spec: ObjectSpec
    start: tuple[float, float]
    targets: Sequence[tuple[float, float]]
    config: ReachConfig
    seed: int
    stroke: tuple[float, float]
    seed_step: int = 1000
    events: list[Event] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.spec.name

    def run(self) -> ProgramGenerator:
        obs: Observation | None = None
        here = self.start
        for k, target in enumerate(self.targets):
            leg = ReachProgram(
                self.layout,
                ReachTask(self.spec, here, target),
                self.config,
                stroke_m=self.stroke,
                seed=self.seed + self.seed_step * k,
            )
            steps = leg.run()
            seen = 0
            current = next(steps)
            while True:
                if obs is None:
                    obs = yield current
                try:
                    current = steps.send(obs)
                except StopIteration as stop:
                    result = stop.value
                    break
                finally:
                    self.events.extend(leg.events[seen:])
                    seen = len(leg.events)
                obs = None
            if result.outcome != "reached":
                return str(result.outcome)
            here = target
        return "reached"


def reach_program(
    layout: Layout,
    task: ActiveTask,
    spec: ObjectSpec,
    start: tuple[float, float],
    seed: int,
    stroke: tuple[float, float],
    timeout_s: float,
) -> ReachLegs:
    """The active object's reach programs: ``reach`` (one target), ``tour`` (its
    waypoints) or ``pass`` (timed passing to ``dst``: centre, pass, settle, position)."""
    cx, cy = layout.module_center(task.module)
    gains = gains_for(ACTIVE_OBJECT)
    if task.kind == "tour":
        targets = [(cx + ox, cy + oy) for ox, oy in task.waypoints]
        config = ReachConfig(gains=gains, timeout_s=timeout_s)
    elif task.kind == "reach":
        targets = [(cx + task.offset[0], cy + task.offset[1])]
        config = ReachConfig(gains=gains, timeout_s=MAX_SIM_S)
    else:
        assert task.dst is not None
        targets = [layout.module_center(task.dst)]
        config = ReachConfig(
            mode="timed", gains=gains, schedule=task.schedule(), timeout_s=MAX_SIM_S
        )
    return ReachLegs(layout, spec, start, targets, config, seed, stroke)


def jittered(xy: tuple[float, float], rng: np.random.Generator) -> tuple[float, float]:
    """A point uniform in the disc of radius ``PLACEMENT_JITTER_M`` around ``xy``."""
    radius = PLACEMENT_JITTER_M * math.sqrt(rng.uniform())
    angle = rng.uniform(0.0, 2 * math.pi)
    return (xy[0] + radius * math.cos(angle), xy[1] + radius * math.sin(angle))


def covered_modules(layout: Layout, heights: Mapping[int, float]) -> set[int]:
    """Modules all four of whose actuators a request commands."""
    return {m for m in range(layout.n_modules) if all(a in heights for a in layout.actuators_of(m))}

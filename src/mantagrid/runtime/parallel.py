"""Many objects at once: a conflict-free plan, one follower program per object, one platform.

The planner (:func:`mantagrid.planning.plan`) gives every moving object a time-indexed module
sequence. Execution keeps the plan's guarantee with a **step barrier**: all objects execute
plan step ``t`` (a pass to the next module, or a wait holding position in the current one)
and only when every object has finished step ``t`` does step ``t + 1`` start. So at any time
the modules in use are those of two consecutive plan steps, which the planner has made
conflict-free. An object whose path has ended positions itself on its target while the
others go on.

Every follower is a :class:`~mantagrid.runtime.reach.ReachProgram` (the same passing, lane
keeping, braking and positioning as a single reach task). Each control step the executor
collects every program's request, merges them with the shared-actuator
:mod:`arbiter <mantagrid.control.arbiter>` (one writer per actuator; passing beats
positioning beats holding; every contested actuator is logged), applies the result, and
sends the observation back to every program.

Failures: an object that is lost or exhausts its retries is reported and the others are
replanned around it (still on the platform, it becomes a parked obstacle); an object that a
pass sends to an unexpected module triggers a replan from where everything is. Replans happen
at a barrier, at most ``max_replans`` times.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from mantagrid.control.arbiter import ActuatorRequest as WriteRequest
from mantagrid.control.arbiter import ArbitrationRecord, Role, arbitrate
from mantagrid.control.position import PositionController
from mantagrid.errors import ConfigError, PlanningError
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.planning import Plan, PlanTask, SeparationPolicy, plan
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene
from mantagrid.runtime.reach import (
    ActuatorRequest,
    Outcome,
    ReachConfig,
    ReachProgram,
    ReachResult,
    ReachTask,
    TaskEvent,
    _Finished,
)


@dataclass(frozen=True)
class ObjectTask:
    """One object of a multi-object run (platform frame, metres)."""

    obj: ObjectSpec
    start: tuple[float, float]
    target: tuple[float, float]
    parked: bool = False

    @property
    def name(self) -> str:
        return self.obj.name


@dataclass
class StepClock:
    """The plan step every follower is allowed to execute, and the actuator locks of passes.

    A pass needs the six actuators of its two modules to itself: two simultaneous passes
    that share an actuator would each ruin the other's slope. A follower takes all its locks
    at once (or none, so there is no deadlock) and waits, holding its object, until it can.
    """

    step: int = 0
    locks: dict[int, str] = field(default_factory=dict)

    def acquire(self, owner: str, actuators: Sequence[int]) -> bool:
        if any(self.locks.get(a, owner) != owner for a in actuators):
            return False
        for actuator in actuators:
            self.locks[actuator] = owner
        return True

    def release(self, owner: str) -> None:
        for actuator in [a for a, o in self.locks.items() if o == owner]:
            del self.locks[actuator]


class FollowerProgram(ReachProgram):
    """A reach program that follows a planned module sequence in step with the others."""

    def __init__(
        self,
        layout: Layout,
        task: ReachTask,
        path: Sequence[int],
        clock: StepClock,
        config: ReachConfig | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(layout, task, config, **kwargs)
        self.path = list(path)
        self.clock = clock
        self.done_step = -1
        """The last plan step this follower has completed."""
        self.deviated = False
        self._holders: dict[int, PositionController] = {}

    def _hold(self, module: int) -> Generator[ActuatorRequest, Observation, None]:
        """Wait for the barrier, keeping the object at its module's centre.

        A PD without the integral: a neighbour's pass takes this module's shared actuators
        (the arbiter gives passing priority), and an integral would wind up meanwhile and
        fling the object when the actuators come back.
        """
        target = (
            self.task.target if module == self.target_module else self.layout.module_center(module)
        )
        if module not in self._holders:
            self._holders[module] = PositionController(
                self.layout,
                module,
                replace(self.gains, ki=0.0),
                period_s=self.period_s,
                stroke_m=self.stroke_m,
                seed=self.seed * 1000 + module + 700,
            )
        step = self._holders[module].step(self._xy(), target)
        yield from self._step("hold", step.commands)

    def _reach(self) -> Generator[ActuatorRequest, Observation, None]:
        for t in range(len(self.path) - 1):
            while self.clock.step < t:
                yield from self._hold(self.path[t])
            src, dst = self.path[t], self.path[t + 1]
            if src != dst:
                needed = sorted(
                    set(self.layout.actuators_of(src)) | set(self.layout.actuators_of(dst))
                )
                waited = False
                while not self.clock.acquire(self.name, needed):
                    if not waited:
                        self._event("wait", f"{self.name} waits for a pass sharing its actuators")
                        waited = True
                    yield from self._hold(src)
                try:
                    if self.config.centre_before_pass:
                        yield from self._centre(src)
                    self._event("route", f"plan step {t}: M{src} -> M{dst}", modules=[src, dst])
                    module = yield from self._hop(src, dst)
                finally:
                    self.clock.release(self.name)
                if module != dst:
                    self.deviated = True
                    self._event("deviated", f"{self.name} is in M{module}, planned M{dst}")
                    raise _Finished("replans_exhausted")
            self.done_step = t
        self.done_step = len(self.path)
        if not (yield from self._final_positioning()):
            self.deviated = True
            self._event("deviated", f"{self.name} left its target module M{self.target_module}")
            raise _Finished("replans_exhausted")


@dataclass
class MultiResult:
    """Every object's result, the plans used and the arbitration log."""

    results: dict[str, ReachResult]
    plans: list[Plan]
    arbitrations: int
    time_s: float
    events: list[TaskEvent] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return all(r.success for r in self.results.values())

    @property
    def makespan(self) -> int:
        return self.plans[0].makespan if self.plans else 0

    def to_list(self) -> list[dict[str, Any]]:
        return [r.to_dict() for r in self.results.values()]


StepHook = Callable[[Observation, Mapping[str, ActuatorRequest], list[ArbitrationRecord]], None]


@dataclass
class _Live:
    program: FollowerProgram
    gen: Generator[ActuatorRequest, Observation, ReachResult]
    request: ActuatorRequest
    transfers: int = 0
    retries: int = 0


def run_parallel(
    platform: Platform,
    tasks: Sequence[ObjectTask],
    config: ReachConfig | None = None,
    *,
    policy: SeparationPolicy | str = "same-module",
    seed: int = 0,
    max_replans: int = 3,
    compensation: str = "level",
    on_step: StepHook | None = None,
    on_event: Callable[[str, TaskEvent], None] | None = None,
) -> MultiResult:
    """Reset ``platform`` with every object at its start and run all tasks in parallel.

    ``compensation`` names a strategy of :mod:`mantagrid.control.compensation` applied while
    any object is being passed: the free actuators of the modules where other objects rest
    (waiting for the barrier, or finished) are set to contain the disturbance (``level``
    keeps their planes; ``none`` leaves them to the resting objects' own controllers).
    """
    from mantagrid.control.compensation import get_strategy

    strategy = get_strategy(compensation)
    layout = platform.layout
    config = config or ReachConfig()
    names = [t.name for t in tasks]
    if len(set(names)) != len(names):
        raise ConfigError("object names in a multi-object run must be unique")
    by_name = {t.name: t for t in tasks}
    observation = platform.reset(
        Scene(tuple(PlacedObject(t.obj, *t.start) for t in tasks), seed=seed)
    )
    t0 = observation.time_s
    results: dict[str, ReachResult] = {}
    carried: dict[str, tuple[int, int, list[int]]] = {}
    plans: list[Plan] = []
    arbitrations = 0
    all_events: list[TaskEvent] = []

    def current_module(name: str) -> int | None:
        pose = observation.objects[name]
        return layout.module_at(*pose.xy) if pose.valid else None

    def start_programs(replan: bool) -> tuple[StepClock, dict[str, _Live]]:
        modules = {t.name: current_module(t.name) for t in tasks}
        skip: set[str] = set()
        if replan:
            for name, occupant in colocated(
                [
                    (t.name, modules[t.name], t.parked or t.name in results)
                    for t in tasks
                    if modules[t.name] is not None
                ]
            ).items():
                skip.add(name)
                task = by_name[name]
                if task.parked or name in results:
                    continue  # a second obstacle in a module that is blocked already
                # pushed into a module another object holds: no plan can start from there,
                # so this object is given up and the others go on
                results[name] = _unfinished(name, task, observation, carried, "displaced")
                all_events.append(
                    TaskEvent(
                        observation.time_s,
                        "displaced",
                        f"{name} shares M{modules[name]} with {occupant}: left out of the plan",
                        {"object": name, "module": modules[name]},
                    )
                )
        plan_tasks = []
        for task in tasks:
            module = modules[task.name]
            finished = task.name in results
            if task.name in skip:
                continue
            if module is None:
                if finished or task.parked:
                    continue  # lost or untracked: no longer an obstacle the planner can use
                raise PlanningError(f"object {task.name!r} is not tracked; cannot plan")
            if task.parked or finished:
                plan_tasks.append(PlanTask.parked_at(task.name, module))
            else:
                plan_tasks.append(PlanTask(task.name, module, layout.module_of(*task.target)))
        the_plan = plan(layout, plan_tasks, policy)
        plans.append(the_plan)
        clock = StepClock()
        live: dict[str, _Live] = {}
        for pt in plan_tasks:
            if pt.parked:
                continue
            task = by_name[pt.name]
            program = FollowerProgram(
                layout,
                ReachTask(task.obj, observation.objects[task.name].xy, task.target),
                the_plan.paths[pt.name],
                clock,
                config,
                period_s=platform.control_period_s,
                stroke_m=(platform.limits.lower_m, platform.limits.upper_m),
                seed=seed * 7919 + len(plans) * 101 + names.index(pt.name),
            )
            gen = program.run()
            live[pt.name] = _Live(program, gen, next(gen))
        return clock, live

    clock, live = start_programs(replan=False)
    replans = 0
    replan_wanted = False
    limit = int(math.ceil((config.timeout_s * 4 + 60.0) / platform.control_period_s))
    seen: dict[str, int] = {}
    for _ in range(limit):
        if not live:
            break
        finished_now: list[str] = []
        requests: dict[str, ActuatorRequest] = {}
        for name, entry in live.items():
            try:
                entry.request = entry.gen.send(observation)
            except StopIteration as stop:
                result: ReachResult = stop.value
                program = entry.program
                if program.deviated:
                    replan_wanted = True
                    base = carried.get(name, (0, 0, []))
                    carried[name] = (
                        base[0] + program.transfers,
                        base[1] + program.retries,
                        base[2] + program.visited,
                    )
                else:
                    results[name] = _merge(result, carried.get(name))
                    if not result.success:
                        replan_wanted = True
                finished_now.append(name)
                continue
            requests[name] = entry.request
            events = entry.program.events[seen.get(name, 0) :]
            seen[name] = len(entry.program.events)
            for event in events:
                all_events.append(event)
                if on_event is not None:
                    on_event(name, event)
        for name in finished_now:
            del live[name]
            seen.pop(name, None)
        # the barrier: the next step starts when every live follower finished this one
        if live and all(e.program.done_step >= clock.step for e in live.values()):
            if replan_wanted and replans < max_replans:
                replans += 1
                replan_wanted = False
                for name, entry in live.items():
                    base = carried.get(name, (0, 0, []))
                    carried[name] = (
                        base[0] + entry.program.transfers,
                        base[1] + entry.program.retries,
                        base[2] + entry.program.visited,
                    )
                    entry.gen.close()
                try:
                    clock, live = start_programs(replan=True)
                except PlanningError as err:
                    all_events.append(
                        TaskEvent(observation.time_s, "plan_failed", f"cannot replan: {err}")
                    )
                    for name in names:
                        if name not in results and not by_name[name].parked:
                            results[name] = _unfinished(
                                name, by_name[name], observation, carried, "plan_failed"
                            )
                    live = {}
                    break
                seen.clear()
                continue
            clock.step += 1
        if not live:
            break
        writes = [
            WriteRequest(
                writer=name,
                role=_role(req.role),
                module=live[name].program.visited[-1] if live[name].program.visited else 0,
                heights=dict(req.heights),
            )
            for name, req in requests.items()
            if req.heights and name in live
        ]
        writes += _compensation_writes(
            strategy, layout, writes, live, results, observation, platform, by_name
        )
        decision = arbitrate(writes)
        arbitrations += len(decision.records)
        commands = np.array(platform.level(), dtype=float)
        for actuator, height in decision.heights.items():
            commands[actuator] = height
        observation = platform.apply(commands)
        if on_step is not None:
            on_step(observation, requests, list(decision.records))
    for name in names:
        if name not in results and not by_name[name].parked:
            results[name] = _unfinished(
                name, by_name[name], observation, carried, "replans_exhausted"
            )
    return MultiResult(
        results={n: results[n] for n in names if n in results},
        plans=plans,
        arbitrations=arbitrations,
        time_s=observation.time_s - t0,
        events=all_events,
    )


def _compensation_writes(
    strategy: Any,
    layout: Layout,
    writes: list[WriteRequest],
    live: Mapping[str, _Live],
    results: Mapping[str, ReachResult],
    observation: Observation,
    platform: Platform,
    by_name: Mapping[str, ObjectTask],
) -> list[WriteRequest]:
    """Compensation requests for the modules of resting objects while a pass is under way."""
    passing = [w for w in writes if w.role == "passing"]
    if not passing or strategy.name == "none":
        return []
    active_modules: set[int] = set()
    commands: dict[int, float] = {}
    for write in passing:
        commands.update(write.heights)
        for module in range(layout.n_modules):
            if set(layout.actuators_of(module)) <= set(write.heights):
                active_modules.add(module)
    resting = {w.writer for w in writes if w.role == "hold"} | {
        name for name in results if name not in live
    }
    resting |= {name for name, task in by_name.items() if task.parked}
    touched = {n for m in active_modules for n in layout.neighbours(m)} - active_modules
    passive: set[int] = set()
    for name in resting:
        pose = observation.objects.get(name)
        here = layout.module_at(*pose.xy) if pose is not None and pose.valid else None
        if here is not None and here in touched:
            passive.add(here)
    if not passive:
        return []
    heights = strategy.compensate(
        layout,
        sorted(active_modules),
        commands,
        passive=sorted(passive),
        stroke_m=(platform.limits.lower_m, platform.limits.upper_m),
        occupied=sorted(passive),
    )
    out = []
    for module in sorted(passive):
        own = {a: h for a, h in heights.items() if a in layout.actuators_of(module)}
        if own:
            out.append(WriteRequest("compensation", "compensation", module, own))
    return out


def colocated(entries: Sequence[tuple[str, int | None, bool]]) -> dict[str, str]:
    """Objects that share a module with another, each mapped to the one that keeps it.

    ``entries`` are (name, module, is_obstacle) in task order, where an obstacle is a parked
    or finished object. A module goes to its first obstacle, else to its first object; the
    others in it are returned (a planner cannot start two objects in one module).
    """
    keeper: dict[int, str] = {}
    for name, module, _obstacle in sorted(entries, key=lambda e: not e[2]):
        if module is not None and module not in keeper:
            keeper[module] = name
    return {
        name: keeper[module]
        for name, module, _ in entries
        if module is not None and keeper[module] != name
    }


def _role(role: str) -> Role:
    """Map a program's request role to the arbiter's priority classes."""
    if role in ("pass", "catch"):
        return "passing"
    if role in ("position", "centre"):
        return "positioning"
    return "hold"


def _merge(result: ReachResult, carried: tuple[int, int, list[int]] | None) -> ReachResult:
    if carried is None:
        return result
    transfers, retries, visited = carried
    result.transfers += transfers
    result.retries += retries
    merged = list(visited)
    for module in result.modules_visited:
        if not merged or merged[-1] != module:
            merged.append(module)
    result.modules_visited = merged
    return result


def _unfinished(
    name: str,
    task: ObjectTask,
    observation: Observation,
    carried: Mapping[str, tuple[int, int, list[int]]],
    outcome: Outcome,
) -> ReachResult:
    pose = observation.objects[name]
    x, y = pose.xy
    transfers, retries, visited = carried.get(name, (0, 0, []))
    return ReachResult(
        object_name=name,
        success=False,
        outcome=outcome,
        final_error_m=math.hypot(x - task.target[0], y - task.target[1]),
        final_position=(x, y),
        time_s=observation.time_s,
        modules_visited=list(visited),
        transfers=transfers,
        retries=retries,
        replans=0,
        start=task.start,
        target=task.target,
    )

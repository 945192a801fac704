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
at a barrier. Each object may be the cause of at most ``max_replans`` of them (it is given up,
``replans_exhausted``, when it deviates once more), so the budget grows with the objects; the
time an object used under earlier plans counts towards its timeout.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from mantagrid.control.arbiter import ActuatorRequest
from mantagrid.control.position import PositionController
from mantagrid.errors import ConfigError, PlanningError
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.planning import Plan, PlanTask, SeparationPolicy, plan
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene
from mantagrid.recording.recorder import Recorder, StepRecord
from mantagrid.runtime.loop import run_episode
from mantagrid.runtime.reach_config import Outcome, ReachConfig, ReachResult, ReachTask
from mantagrid.runtime.reach_program import ReachProgram, _Finished
from mantagrid.runtime.resting_compensation import RestingObjectsCompensation


@dataclass(frozen=True)
class ObjectTask:
    """One object of a multi-object run (platform frame, metres)."""

    obj: ObjectSpec
    start: tuple[float, float]
    target: tuple[float, float]
    parked: bool = False
    timeout_s: float | None = None
    """This object's own time limit (a long route needs more than a short one); None: the
    run config's ``timeout_s``."""

    def __post_init__(self) -> None:
        if self.timeout_s is not None and not (
            math.isfinite(self.timeout_s) and self.timeout_s > 0.0
        ):
            raise ConfigError(f"{self.name}: timeout {self.timeout_s!r} s must be positive")

    def reach_config(self, config: ReachConfig) -> ReachConfig:
        """The run's ``config`` with this object's own timeout, where it has one."""
        if self.timeout_s is None:
            return config
        return config.model_copy(update={"timeout_s": self.timeout_s})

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
                self.gains.model_copy(update={"ki": 0.0}),
                period_s=self.period_s,
                stroke_m=self.stroke_m,
                seed=self.seed * 1000 + module + 700,
                stuck_m=self.dead.stuck_m,
            )
        step = self._holders[module].step(self._xy(), target)
        self.waited_s += self.period_s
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
                    if self.config.centring.enabled:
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


def _episode_budget_s(config: ReachConfig, supervisor: ParallelSupervisor) -> float:
    """The simulated time after which a multi-object run stops whatever is left (a safety
    net: every object has its own timeout): four of the longest timeouts, or, where waiting
    does not count towards an object's timeout, one more per step of the plan (each can be
    a wait)."""
    longest = max(
        (config.timeout_s if t.timeout_s is None else t.timeout_s for t in supervisor.tasks),
        default=config.timeout_s,
    )
    if config.timeout_counts_waiting:
        return longest * 4 + 60.0
    makespan = supervisor.plans[0].makespan if supervisor.plans else 0
    return longest * (4 + makespan) + 60.0


@dataclass
class MultiResult:
    """Every object's result, the plans used and the arbitration count."""

    results: dict[str, ReachResult]
    """The moving objects' results."""
    plans: list[Plan]
    arbitrations: int
    time_s: float
    events: list[Event] = field(default_factory=list)
    parked: dict[str, ReachResult] = field(default_factory=dict)
    """The parked objects' results (outcome ``parked``; success: still in their module)."""

    @property
    def success(self) -> bool:
        """Every moving object reached its target (a run of parked objects only succeeds)."""
        return all(r.success for r in self.results.values())

    @property
    def makespan(self) -> int:
        return self.plans[0].makespan if self.plans else 0

    def to_list(self) -> list[dict[str, Any]]:
        """Every object's result, the moving ones first, then the parked ones."""
        return [r.to_dict() for r in (*self.results.values(), *self.parked.values())]


Carried = tuple[int, int, list[int], float]
"""What an object's earlier (replaced) programs did: transfers, retries, modules visited,
and the time that counts towards its timeout."""


class ParallelSupervisor:
    """The plan, the step barrier and the replans of a multi-object run (a loop
    :class:`~mantagrid.runtime.loop.Supervisor`)."""

    def __init__(
        self,
        platform: Platform,
        tasks: Sequence[ObjectTask],
        config: ReachConfig,
        policy: SeparationPolicy | str,
        seed: int,
        max_replans: int,
    ) -> None:
        self.layout = platform.layout
        self.platform = platform
        self.tasks = list(tasks)
        self.by_name = {t.name: t for t in tasks}
        self.names = [t.name for t in tasks]
        self.config = config
        self.policy = policy
        self.seed = seed
        self.max_replans = max_replans
        self.results: dict[str, ReachResult] = {}
        self.carried: dict[str, Carried] = {}
        self.plans: list[Plan] = []
        self.events: list[Event] = []
        self.programs: dict[str, FollowerProgram] = {}
        self.clock = StepClock()
        self.replans = 0
        self.replan_wanted = False
        self.deviations: dict[str, int] = {}
        """How many replans each object caused by ending where its plan did not say."""

    # ------------------------------------------------------------------ bookkeeping
    def _carry(self, name: str, program: FollowerProgram) -> None:
        transfers, retries, visited, _ = self._carried(name)
        self.carried[name] = (
            transfers + program.transfers,
            retries + program.retries,
            visited + program.visited,
            program.active_time_s(),  # the earlier programs' time is in it already
        )

    def _carried(self, name: str) -> Carried:
        return self.carried.get(name, (0, 0, [], 0.0))

    def finished(self, name: str, result: Any) -> None:
        program = self.programs.pop(name)
        if program.deviated:
            self.replan_wanted = True
            self.deviations[name] = self.deviations.get(name, 0) + 1
            if self.deviations[name] > self.max_replans:  # its own budget is spent
                self.results[name] = _merge(result, self.carried.get(name))
            else:
                self._carry(name, program)
        else:
            self.results[name] = _merge(result, self.carried.get(name))
            if not result.success:
                self.replan_wanted = True

    def between(
        self, observation: Observation, running: Mapping[str, Any]
    ) -> Mapping[str, FollowerProgram] | None:
        """The barrier: when every running follower finished the plan step, the next step
        starts, or, if an object failed or deviated, everything is replanned."""
        if not running or any(p.done_step < self.clock.step for p in self.programs.values()):
            return None
        if self.replan_wanted and self.replans < self.max_replans * len(self.names):
            self.replans += 1
            self.replan_wanted = False
            for name, program in self.programs.items():
                self._carry(name, program)
            try:
                return self.start(observation, replan=True)
            except PlanningError as err:
                self.events.append(
                    Event(observation.time_s, "plan_failed", f"cannot replan: {err}")
                )
                for name in self.names:
                    if name not in self.results and not self.by_name[name].parked:
                        self.results[name] = _unfinished(
                            name, self.by_name[name], observation, self.carried, "plan_failed"
                        )
                self.programs = {}
                return {}
        self.clock.step += 1
        return None

    def resting(self, requests: Mapping[str, ActuatorRequest]) -> set[str]:
        """Objects at rest: holding (with a request), finished, or parked."""
        resting = {n for n, r in requests.items() if r.heights and r.role == "hold"}
        resting |= {n for n in self.results if n not in requests}
        return resting | {n for n, t in self.by_name.items() if t.parked}

    # ------------------------------------------------------------------ planning
    def _module(self, observation: Observation, name: str) -> int | None:
        pose = observation.objects[name]
        return self.layout.module_at(*pose.xy) if pose.valid else None

    def _drop_colocated(
        self, observation: Observation, modules: Mapping[str, int | None]
    ) -> set[str]:
        """Objects pushed into a module another object holds: no plan can start from
        there, so each is given up (``displaced``) and the others go on."""
        skip: set[str] = set()
        entries = [
            (t.name, modules[t.name], t.parked or t.name in self.results)
            for t in self.tasks
            if modules[t.name] is not None
        ]
        for name, occupant in colocated(entries).items():
            skip.add(name)
            task = self.by_name[name]
            if task.parked or name in self.results:
                continue  # a second obstacle in a module that is blocked already
            self.results[name] = _unfinished(name, task, observation, self.carried, "displaced")
            self.events.append(
                Event(
                    observation.time_s,
                    "displaced",
                    f"{name} shares M{modules[name]} with {occupant}: left out of the plan",
                    {"object": name, "module": modules[name]},
                )
            )
        return skip

    def _plan_tasks(self, modules: Mapping[str, int | None], skip: set[str]) -> list[PlanTask]:
        out = []
        for task in self.tasks:
            module = modules[task.name]
            finished = task.name in self.results
            if task.name in skip:
                continue
            if module is None:
                if finished or task.parked:
                    continue  # lost or untracked: no longer an obstacle the planner can use
                raise PlanningError(f"object {task.name!r} is not tracked; cannot plan")
            if task.parked or finished:
                out.append(PlanTask.parked_at(task.name, module))
            else:
                out.append(PlanTask(task.name, module, self.layout.module_of(*task.target)))
        return out

    def _give_up_blocked(
        self, observation: Observation, plan_tasks: list[PlanTask]
    ) -> list[PlanTask]:
        """At a replan, an object whose target module now holds an object at rest (one that
        finished there, was given up there or is parked) has no plan: it is given up with
        the outcome ``target_blocked`` (an event names the other object) and stays where it
        is, an obstacle, while the others are replanned. Repeated until none is left, since
        the module of an object given up may be another's target. (Before, the planner's
        refusal ended every remaining object as ``plan_failed``.)"""
        tasks = list(plan_tasks)
        while True:
            resting = {t.start: t.name for t in tasks if t.parked}
            blocked = [(i, t) for i, t in enumerate(tasks) if not t.parked and t.target in resting]
            if not blocked:
                return tasks
            for i, t in blocked:
                blocker = resting[t.target]
                self.results[t.name] = _unfinished(
                    t.name, self.by_name[t.name], observation, self.carried, "target_blocked"
                )
                self.events.append(
                    Event(
                        observation.time_s,
                        "target_blocked",
                        f"{t.name}: its target M{t.target} holds {blocker}; given up",
                        {"object": t.name, "module": t.target, "blocker": blocker},
                    )
                )
                tasks[i] = PlanTask.parked_at(t.name, t.start)

    def start(self, observation: Observation, *, replan: bool) -> dict[str, FollowerProgram]:
        """Plan from where every object is; a follower program per moving object."""
        modules = {t.name: self._module(observation, t.name) for t in self.tasks}
        skip = self._drop_colocated(observation, modules) if replan else set()
        plan_tasks = self._plan_tasks(modules, skip)
        if replan:
            plan_tasks = self._give_up_blocked(observation, plan_tasks)
        the_plan = plan(self.layout, plan_tasks, self.policy, dead=self.platform.dead_actuators)
        self.plans.append(the_plan)
        self.clock = StepClock()
        self.programs = {}
        for pt in plan_tasks:
            if pt.parked:
                continue
            task = self.by_name[pt.name]
            self.programs[pt.name] = FollowerProgram(
                self.layout,
                ReachTask(task.obj, observation.objects[task.name].xy, task.target),
                the_plan.paths[pt.name],
                self.clock,
                task.reach_config(self.config),
                period_s=self.platform.control_period_s,
                stroke_m=(self.platform.limits.lower_m, self.platform.limits.upper_m),
                seed=self.seed * 7919 + len(self.plans) * 101 + self.names.index(pt.name),
                dead=self.platform.dead_actuators,
                spent_s=self._carried(pt.name)[3],
            )
        return dict(self.programs)


class _Tally:
    """Counts arbitrations and keeps every event (a loop recorder)."""

    def __init__(self) -> None:
        self.arbitrations = 0
        self.events: list[Event] = []

    def record_step(self, step: StepRecord) -> None:
        self.arbitrations += len(step.arbitrations)

    def record_event(self, event: Event, source: str | None) -> None:
        self.events.append(event)


def run_parallel(
    platform: Platform,
    tasks: Sequence[ObjectTask],
    config: ReachConfig | None = None,
    *,
    policy: SeparationPolicy | str = "same-module",
    seed: int = 0,
    max_replans: int = 3,
    compensation: str = "level",
    recorders: Sequence[Recorder] = (),
) -> MultiResult:
    """Reset ``platform`` with every object at its start and run all tasks in parallel.

    ``compensation`` names a strategy of :mod:`mantagrid.control.compensation` applied while
    any object is being passed: the free actuators of the modules where other objects rest
    (waiting for the barrier, or finished) are set to contain the disturbance (``level``
    keeps their planes; ``none`` leaves them to the resting objects' own controllers).
    """
    from mantagrid.control.compensation import get_strategy

    strategy = get_strategy(compensation)
    config = config or ReachConfig()
    names = [t.name for t in tasks]
    if len(set(names)) != len(names):
        raise ConfigError("object names in a multi-object run must be unique")
    observation = platform.reset(
        Scene(tuple(PlacedObject(t.obj, *t.start) for t in tasks), seed=seed)
    )
    t0 = observation.time_s
    supervisor = ParallelSupervisor(platform, tasks, config, policy, seed, max_replans)
    programs = supervisor.start(observation, replan=False)
    tally = _Tally()
    episode = run_episode(
        platform,
        programs,
        observation,
        max_steps=int(math.ceil(_episode_budget_s(config, supervisor) / platform.control_period_s)),
        recorders=[*recorders, tally],
        compensator=RestingObjectsCompensation(
            strategy, supervisor, (platform.limits.lower_m, platform.limits.upper_m)
        ),
        supervisor=supervisor,
        min_steps=int(math.ceil(config.success.settle_time_s / platform.control_period_s)),
    )
    results = supervisor.results
    for name in names:
        if name not in results and not supervisor.by_name[name].parked:
            results[name] = _unfinished(
                name,
                supervisor.by_name[name],
                episode.observation,
                supervisor.carried,
                "replans_exhausted",
            )
    return MultiResult(
        results={n: results[n] for n in names if n in results},
        plans=supervisor.plans,
        arbitrations=tally.arbitrations,
        time_s=episode.observation.time_s - t0,
        events=tally.events,
        parked={
            t.name: _parked(platform.layout, t, episode.observation, t0) for t in tasks if t.parked
        },
    )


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


def _merge(result: ReachResult, carried: Carried | None) -> ReachResult:
    if carried is None:
        return result
    transfers, retries, visited, _ = carried
    result.transfers += transfers
    result.retries += retries
    merged = list(visited)
    for module in result.modules_visited:
        if not merged or merged[-1] != module:
            merged.append(module)
    result.modules_visited = merged
    return result


def _parked(layout: Layout, task: ObjectTask, observation: Observation, t0: float) -> ReachResult:
    """A parked object's result: where it ended, and whether it is still in its module."""
    pose = observation.objects.get(task.name)
    start_module = layout.module_of(*task.start)
    if pose is None or not pose.valid:
        final, module = None, None
    else:
        final, module = pose.xy, layout.module_at(*pose.xy)
    return ReachResult(
        object_name=task.name,
        success=module == start_module,
        outcome="parked",
        final_error_m=None if final is None else math.dist(final, task.start),
        final_position=final,
        time_s=observation.time_s - t0,
        modules_visited=[start_module] + ([module] if module not in (None, start_module) else []),
        transfers=0,
        retries=0,
        replans=0,
        start=task.start,
        target=task.start,
    )


def _unfinished(
    name: str,
    task: ObjectTask,
    observation: Observation,
    carried: Mapping[str, Carried],
    outcome: Outcome,
) -> ReachResult:
    pose = observation.objects[name]
    x, y = pose.xy
    transfers, retries, visited, _ = carried.get(name, (0, 0, [], 0.0))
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

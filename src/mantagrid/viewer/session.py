"""An interactive run (``mantagrid view``): objects on a platform, sent by the page.

The session runs episodes of the parallel executor (``runtime/parallel.py``: the planner,
one follower per moving object, the step barrier, the compensation of resting objects)
through the one episode loop, with the :class:`~mantagrid.viewer.live.LiveViewer` as a
recorder. Every object without a target is parked where it is; an idle program keeps the
episode (and the physics) going when no object moves. A target or a new object from the
page ends the episode at the next period; the next one is planned from where everything
is. A new strategy applies at once.

A MuJoCo model cannot gain a body while it runs: adding an object resets the platform with
every object where it is (and upright) plus the new one, in the first free module; the
simulation clock starts again at 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from mantagrid.control.compensation import get_strategy
from mantagrid.errors import PlanningError, SceneError
from mantagrid.events import Event
from mantagrid.objects import ObjectSpec, with_name
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene
from mantagrid.runtime.loop import run_episode
from mantagrid.runtime.parallel import ObjectTask, ParallelSupervisor
from mantagrid.runtime.programs import GeneratorProgram, ProgramGenerator, request
from mantagrid.runtime.reach_config import ReachConfig
from mantagrid.runtime.resting_compensation import RestingObjectsCompensation
from mantagrid.viewer.live import LiveViewer
from mantagrid.viewer.page_commands import AddCommand, CompensationCommand, TargetCommand

IDLE = "viewer-idle"
"""The name of the program that keeps an episode going while nothing moves."""
MAX_REPLANS = 3


def _idle() -> ProgramGenerator:
    while True:
        yield request(IDLE, "hold", {})


class _Watch:
    """The executor's supervisor, ended early when the page asks for something or the
    session's time is up (a loop :class:`~mantagrid.runtime.loop.Supervisor`)."""

    def __init__(self, inner: ParallelSupervisor, session: ViewSession) -> None:
        self.inner = inner
        self.session = session

    @property
    def events(self) -> list[Event]:
        return self.inner.events

    def finished(self, name: str, result: Any) -> None:
        if name != IDLE:
            self.inner.finished(name, result)
            if name in self.inner.results:  # reached, or given up: parked from now on
                self.session.targets.pop(name, None)
                self.session.show_plan(self.inner)

    def between(self, observation: Observation, running: Mapping[str, Any]) -> Any:
        if not running:  # stopped: the loop ends here
            return None
        if self.session.should_stop(observation):
            return {}
        moving = {n: p for n, p in running.items() if n != IDLE}
        if not moving:
            return None
        replacement = self.inner.between(observation, moving)
        if replacement is None:
            return None
        self.session.show_plan(self.inner)
        return {**replacement, IDLE: GeneratorProgram(IDLE, _idle())}


class ViewSession:
    """Objects on ``platform`` shown by ``viewer``, sent to targets from the page."""

    def __init__(
        self,
        platform: Platform,
        viewer: LiveViewer,
        config: ReachConfig,
        *,
        policy: str = "same-module",
        compensation: str = "level",
        seed: int = 0,
    ) -> None:
        self.platform = platform
        self.viewer = viewer
        self.config = config
        self.policy = policy
        self.strategy = get_strategy(compensation)
        self.seed = seed
        self.targets: dict[str, tuple[float, float]] = {}
        self.objects: list[ObjectSpec] = []
        self.observation: Observation | None = None
        self.deadline_s: float | None = None
        self.elapsed_s = 0.0
        """Simulated time over every reset."""
        self.supervisor: ParallelSupervisor | None = None
        self.compensator: RestingObjectsCompensation | None = None
        self.episodes = 0
        self._pending: list[TargetCommand | AddCommand] = []
        viewer.on_compensation = self.set_compensation

    # ------------------------------------------------------------------ setting up
    def start(self, placed: Sequence[PlacedObject]) -> Observation:
        """Reset the platform with ``placed`` and show it."""
        self.objects = [p.spec for p in placed]
        self.observation = self.platform.reset(Scene(tuple(placed), seed=self.seed))
        self.viewer.reset(self.objects, self.observation)
        return self.observation

    def send(self, name: str, target: tuple[float, float]) -> None:
        """Send ``name`` to ``target`` (what a click on the sheet does)."""
        self.viewer.send_target(name, target)

    def set_compensation(self, strategy: str) -> None:
        self.strategy = get_strategy(strategy)
        if self.compensator is not None:
            self.compensator.strategy = self.strategy

    # ------------------------------------------------------------------ running
    def run(self, seconds: float | None = None) -> Observation:
        """Run until ``seconds`` of simulated time have passed (None: until the viewer is
        closed); return the last observation."""
        if self.observation is None:
            raise SceneError("start the session with its objects first")
        self.deadline_s = None if seconds is None else self._clock(self.observation) + seconds
        while not self._done(self.observation):
            self._apply_pending()
            self.observation = self._episode(self.observation)
        return self.observation

    def _done(self, observation: Observation) -> bool:
        if self.viewer.closed:
            return True
        return self.deadline_s is not None and self._clock(observation) >= self.deadline_s

    def _clock(self, observation: Observation) -> float:
        return self.elapsed_s + observation.time_s

    def should_stop(self, observation: Observation) -> bool:
        """Called every period: take the page's requests; stop for a target or an object."""
        for command in self.viewer.take_commands():
            if isinstance(command, CompensationCommand):
                self.set_compensation(command.strategy)
            else:
                self._pending.append(command)
        return bool(self._pending) or self._done(observation)

    def _episode(self, observation: Observation) -> Observation:
        tasks = self._tasks(observation)
        supervisor = ParallelSupervisor(
            self.platform, tasks, self.config, self.policy, self.seed + self.episodes, MAX_REPLANS
        )
        self.episodes += 1
        try:
            programs: dict[str, Any] = dict(supervisor.start(observation, replan=False))
        except PlanningError as err:
            self.viewer.note(Event(observation.time_s, "plan_failed", f"cannot plan: {err}"))
            self.targets.clear()
            supervisor = ParallelSupervisor(
                self.platform, self._tasks(observation), self.config, self.policy, self.seed, 0
            )
            programs = dict(supervisor.start(observation, replan=False))
        programs[IDLE] = GeneratorProgram(IDLE, _idle())
        self.supervisor = supervisor
        self.compensator = RestingObjectsCompensation(
            self.strategy, supervisor, (self.platform.limits.lower_m, self.platform.limits.upper_m)
        )
        self.show_plan(supervisor)
        episode = run_episode(
            self.platform,
            programs,
            observation,
            max_steps=10**9,
            recorders=[self.viewer],
            compensator=self.compensator,
            supervisor=_Watch(supervisor, self),
        )
        for name in supervisor.results:
            self.targets.pop(name, None)  # reached or given up: parked from now on
        self.viewer.scene.set_targets(self.targets)
        return episode.observation

    def _tasks(self, observation: Observation) -> list[ObjectTask]:
        out = []
        for spec in self.objects:
            here = observation.objects[spec.name].xy
            target = self.targets.get(spec.name)
            out.append(ObjectTask(spec, here, target or here, parked=target is None))
        return out

    def show_plan(self, supervisor: ParallelSupervisor) -> None:
        """The targets and the modules of the latest plan, in the page."""
        routes: dict[str, Sequence[int]] = {}
        if supervisor.plans:
            for name, path in supervisor.plans[-1].paths.items():
                if name in self.targets:
                    routes[name] = [m for i, m in enumerate(path) if i == 0 or path[i - 1] != m]
        self.viewer.scene.set_targets(self.targets)
        self.viewer.scene.set_routes(routes)

    # ------------------------------------------------------------------ the page's requests
    def _apply_pending(self) -> None:
        pending, self._pending = self._pending, []
        assert self.observation is not None
        for command in pending:
            if isinstance(command, TargetCommand):
                self.targets[command.name] = command.target
                x, y = command.target
                self.viewer.note(
                    Event(
                        self.observation.time_s,
                        "target",
                        f"{command.name} to ({x:+.2f}, {y:+.2f})",
                        {"object": command.name},
                    )
                )
            else:
                self._add(command.spec)

    def _add(self, spec: ObjectSpec) -> None:
        """Reset with every object where it is plus ``spec`` in the first free module."""
        assert self.observation is not None
        names = {s.name for s in self.objects}
        name, k = spec.name, 2
        while name in names:
            name, k = f"{spec.name}{k}", k + 1
        spec = with_name(spec, name) if name != spec.name else spec
        placed = [PlacedObject(s, *self.observation.objects[s.name].xy) for s in self.objects]
        spot = self._free_module(placed, spec)
        if spot is None:
            self.viewer.note(
                Event(self.observation.time_s, "add_failed", f"no free module for {name}")
            )
            return
        self.elapsed_s += self.observation.time_s
        self.start([*placed, PlacedObject(spec, *spot)])
        self.viewer.note(Event(0.0, "added", f"{name} added: the platform was reset"))

    def _free_module(
        self, placed: Sequence[PlacedObject], spec: ObjectSpec
    ) -> tuple[float, float] | None:
        layout = self.platform.layout
        for module in range(layout.n_modules):
            cx, cy = layout.module_center(module)
            clear = all(
                math.hypot(p.x - cx, p.y - cy) > p.spec.footprint_radius_m + spec.footprint_radius_m
                and layout.module_at(p.x, p.y) != module
                for p in placed
            )
            if clear:
                return (cx, cy)
        return None

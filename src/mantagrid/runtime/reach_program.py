"""One object to one target point: route, pass hop by hop, then position control.

The task runs as a *program*: a generator that, at every control step, yields the actuator
heights it wants (an :class:`ActuatorRequest`) and receives the next
:class:`~mantagrid.platform.base.Observation`. The single-object executor
(:func:`run_reach`) drives one program against a platform; a parallel executor can drive
many, merging their requests. The program never touches the platform itself.

Phases (each logged as an event):

1. ``route``: the module of the object and of the target; a module route from the router
   (Manhattan by default, the multi-object planner's interface).
2. For every hop: ``centre`` (position control to the module centre, bounded, so each pass
   starts where the schedules were measured), then ``pass``:

   * ``timed`` mode, the paper's: raise for ``t_raise``, level for ``t_settle``, read the
     tracker; in the next module the hop succeeded, still in the first module it is retried
     with larger ``h_raise`` and ``t_raise``, anywhere else the route is planned again.
   * ``closed-loop`` mode, ours: the slope ramps up to ``h_raise`` and is held until the
     tracker sees the object ``handover_margin_m`` past the shared boundary; then the
     destination module's position controller takes over its four actuators (which include
     the two shared ones) and brakes the object towards the destination's centre, while the
     source's own actuators level. Light or irregular objects do not overshoot.

3. ``position``: PID on the target module until the object is within ``threshold_m`` of the
   target and slower than ``settle_speed_mps`` for ``settle_time_s``; then, with
   ``config.refine.aim_m``, ``refine`` towards that aim for a bounded time
   (:mod:`mantagrid.runtime.settling`).

Failures are outcomes, not exceptions: ``lost`` (off the platform), ``stale_tracking``
(no valid pose for ``stale_wait_s`` while the surface is held level), ``timeout``,
``retries_exhausted``, ``replans_exhausted`` and ``actuator_dead`` (dead actuators leave no
route to the target module, or leave it unable to position: the event names them).

Dead actuators (:class:`~mantagrid.dead_actuators.DeadActuators`, the platform's): the
route avoids every pass that would move one (:class:`~mantagrid.planning.routes.AvoidingRouter`),
the position controllers fit their plane through a dead corner, and every request holds a
dead actuator at its stuck height.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Generator, Mapping
from typing import Any

from mantagrid.control.arbiter import ActuatorRequest
from mantagrid.control.passing import (
    PassingSchedule,
    directional_passing_commands,
    retry_schedules,
)
from mantagrid.control.position import PositionController
from mantagrid.dead_actuators import DeadActuators, actuator_names
from mantagrid.errors import RouteBlockedError
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.planning.routes import AvoidingRouter, ManhattanRouter, ModuleRouter
from mantagrid.platform.base import Observation
from mantagrid.runtime.programs import request
from mantagrid.runtime.reach_config import (
    LOST_EVENTS,
    Outcome,
    ReachConfig,
    ReachResult,
    ReachTask,
)
from mantagrid.runtime.settling import SettlingPhases


class _Reroute(Exception):
    """Raised inside a program when an actuator died under it: plan again from here."""


class _Finished(Exception):
    """Raised inside a program to end it with an outcome."""

    def __init__(self, outcome: Outcome) -> None:
        super().__init__(outcome)
        self.outcome = outcome


ProgramGen = Generator[ActuatorRequest, Observation, ReachResult]


def _blended(
    start: Mapping[int, float], end: Mapping[int, float], weight: float
) -> dict[int, float]:
    """Every actuator of ``start`` a ``weight`` of the way to its height in ``end`` (level,
    0, where ``end`` has none: a source module's own actuators after a pass)."""
    return {a: h + weight * (end.get(a, 0.0) - h) for a, h in start.items()}


class ReachProgram(SettlingPhases):
    """The step-by-step program of one reach task (see the module docstring)."""

    def __init__(
        self,
        layout: Layout,
        task: ReachTask,
        config: ReachConfig | None = None,
        *,
        period_s: float = 0.1,
        stroke_m: tuple[float, float] = (-0.2, 0.2),
        router: ModuleRouter | None = None,
        seed: int = 0,
        dead: DeadActuators | None = None,
        spent_s: float = 0.0,
    ) -> None:
        self.layout = layout
        self.spent_s = spent_s
        """Time the task used before this program (under earlier plans of a multi-object
        run), counted towards its timeout as this program's own is."""
        self.task = task
        self.config = config or ReachConfig()
        self.period_s = period_s
        self.stroke_m = stroke_m
        self.dead = dead or DeadActuators(layout)
        self._own_router = router is None
        self.router: ModuleRouter = router or self._default_router()
        self.seed = seed
        self.name = task.obj.name
        self.target_module = layout.module_of(*task.target)  # raises outside the workspace
        layout.module_of(*task.start)
        self.gains = self.config.gains_for(task.obj)
        self.schedule = self.config.schedule_for(task.obj)
        self.events: list[Event] = []
        self.visited: list[int] = []
        self.transfers = 0
        self.retries = 0
        self.replans = 0
        self._obs: Observation | None = None
        self._t0: float | None = None
        self.waited_s = 0.0
        """Time spent waiting for other objects (a multi-object run's followers); with
        ``config.timeout_counts_waiting`` False it does not count towards the timeout."""
        self._history: deque[tuple[float, float, float]] = deque(maxlen=3)
        self._routing = False
        """Inside the route-and-pass loop, where an actuator's death plans again."""
        self._controllers: dict[int, PositionController] = {}

    # ------------------------------------------------------------------ helpers
    def _default_router(self) -> ModuleRouter:
        return AvoidingRouter(self.dead) if self.dead else ManhattanRouter()

    def _learn_dead(self, data: Mapping[str, Any]) -> bool:
        """An ``actuator_dead`` event: take the new dead actuators in (the controllers are
        rebuilt to fit their planes through the stuck corners); True if any was new."""
        stuck = {int(a): float(h) for a, h in dict(data.get("stuck_m", {})).items()}
        if all(self.dead.stuck_m.get(a) == h for a, h in stuck.items()):
            return False  # known already (the platform's first observation names them too)
        self.dead = DeadActuators(self.layout, {**self.dead.stuck_m, **stuck})
        self._controllers.clear()
        if self._own_router:
            self.router = self._default_router()
        self._event("replan", f"dead: {actuator_names(stuck)}; planning again from here")
        return True

    def _event(self, kind: str, message: str, **data: Any) -> None:
        time_s = self._obs.time_s if self._obs is not None else 0.0
        self.events.append(Event(time_s, kind, message, data))

    def _controller(self, module: int) -> PositionController:
        if module not in self._controllers:
            self._controllers[module] = PositionController(
                self.layout,
                module,
                self.gains,
                period_s=self.period_s,
                stroke_m=self.stroke_m,
                seed=self.seed * 1000 + module,
                stuck_m=self.dead.stuck_m,
            )
        return self._controllers[module]

    def _request(self, phase: str, heights: Mapping[int, float]) -> ActuatorRequest:
        if self.dead:
            heights = {
                a: self.dead.stuck_m.get(a, h) for a, h in heights.items()
            }  # a dead actuator is where it is stuck, whatever a phase would like
        return request(self.name, phase, heights, self.visited[-1] if self.visited else 0)

    def _xy(self) -> tuple[float, float]:
        assert self._obs is not None
        return self._obs.objects[self.name].xy

    def _speed(self) -> float:
        """Mean speed over the last few valid poses (m/s)."""
        if len(self._history) < 2:
            return math.inf
        t0, x0, y0 = self._history[0]
        t1, x1, y1 = self._history[-1]
        if t1 <= t0:
            return math.inf
        return math.hypot(x1 - x0, y1 - y0) / (t1 - t0)

    def _module_now(self) -> int:
        module = self.layout.module_at(*self._xy())
        if module is None:
            self._event("lost", f"{self.name} is outside the workspace at {self._xy()}")
            raise _Finished("lost")
        return module

    def _step(
        self, role: str, heights: Mapping[int, float]
    ) -> Generator[ActuatorRequest, Observation, None]:
        """Yield one request; take in the observation; check lost, stale and timeout."""
        obs = yield self._request(role, heights)
        self._take(obs)
        pose = obs.objects[self.name]
        if not pose.valid:
            self._event("tracking_stale", f"no valid pose of {self.name}; holding level")
            waited = 0.0
            while not obs.objects[self.name].valid:
                if waited >= self.config.stale_wait_s:
                    self._event(
                        "failed", f"tracking stale for {waited:.1f} s", outcome="stale_tracking"
                    )
                    raise _Finished("stale_tracking")
                obs = yield self._request("hold", {})
                self._take(obs)
                waited += self.period_s
            self._event("tracking_back", f"tracking of {self.name} back after {waited:.1f} s")

    def _take(self, obs: Observation) -> None:
        self._obs = obs
        if self._t0 is None:
            self._t0 = obs.time_s
        reroute = False
        for event in obs.events:
            if event.kind in LOST_EVENTS and event.data.get("object") == self.name:
                self._event("lost", event.message, platform_event=event.kind)
                raise _Finished("lost")
            if event.kind == "actuator_dead":
                reroute = self._learn_dead(event.data) or reroute
        pose = obs.objects[self.name]
        if pose.valid:
            x, y = pose.xy
            self._history.append((pose.timestamp_s, x, y))
            module = self.layout.module_at(x, y)
            if module is not None and (not self.visited or self.visited[-1] != module):
                self.visited.append(module)
        if self.active_time_s() > self.config.timeout_s:
            self._event("failed", f"timeout after {self.config.timeout_s:g} s", outcome="timeout")
            raise _Finished("timeout")
        if reroute and self._routing:
            raise _Reroute()

    def active_time_s(self) -> float:
        """The task's time so far that counts towards its timeout."""
        if self._obs is None or self._t0 is None:
            return self.spent_s
        active = self.spent_s + self._obs.time_s - self._t0
        if not self.config.timeout_counts_waiting:
            active -= self.waited_s
        return active

    # ------------------------------------------------------------------ phases
    def _position(
        self, module: int, target: tuple[float, float], role: str
    ) -> Generator[ActuatorRequest, Observation, None]:
        step = self._controller(module).step(self._xy(), target)
        yield from self._step(role, step.commands)

    def _centre(self, module: int) -> Generator[ActuatorRequest, Observation, None]:
        centre = self.layout.module_center(module)
        self._event("phase", f"centring {self.name} in M{module}", phase="centre", module=module)
        self._controller(module).reset()
        elapsed = 0.0
        while elapsed < self.config.centring.timeout_s:
            x, y = self._xy()
            if (
                math.hypot(x - centre[0], y - centre[1]) < self.config.centring.tolerance_m
                and self._speed() < 0.05
            ):
                break
            yield from self._position(module, centre, "centre")
            elapsed += self.period_s
        yield from self._hold_level(0.3)

    def _hold_level(self, seconds: float) -> Generator[ActuatorRequest, Observation, None]:
        for _ in range(max(1, int(round(seconds / self.period_s)))):
            yield from self._step("settle", {})

    def _pass_heights(
        self, src: int, dst: int, h: float, far_side_m: float | None = None
    ) -> dict[int, float]:
        """Heights of a pass; ``far_side_m`` overrides the destination's own actuators."""
        commands = directional_passing_commands(self.layout, src, dst, h, self.config.direction)
        if far_side_m is not None:
            for actuator in self.layout.exclusive_actuators(dst, src):
                commands[actuator] = far_side_m
        involved = set(self.layout.actuators_of(src)) | set(self.layout.actuators_of(dst))
        return {a: float(commands[a]) for a in sorted(involved)}

    def _past_boundary(self, src: int, dst: int) -> float:
        """Signed distance of the object past the src/dst boundary along the travel."""
        dx, dy = self.layout.direction(src, dst)
        sx, sy = self.layout.module_center(src)
        half = self.layout.pitch_m / 2
        bx, by = sx + dx * half, sy + dy * half
        x, y = self._xy()
        return (x - bx) * dx + (y - by) * dy

    def _attempt_timed(
        self, src: int, dst: int, schedule: PassingSchedule
    ) -> Generator[ActuatorRequest, Observation, None]:
        heights = self._pass_heights(src, dst, schedule.h_raise_m)
        for _ in range(max(1, int(round(schedule.t_raise_s / self.period_s)))):
            yield from self._step("pass", heights)
        yield from self._hold_level(schedule.t_settle_s)

    def _velocity(self) -> tuple[float, float]:
        """Mean velocity over the last few valid poses (m/s); zero when unknown."""
        if len(self._history) < 2:
            return (0.0, 0.0)
        t0, x0, y0 = self._history[0]
        t1, x1, y1 = self._history[-1]
        if t1 <= t0:
            return (0.0, 0.0)
        return ((x1 - x0) / (t1 - t0), (y1 - y0) / (t1 - t0))

    def _lateral(self, src: int, dst: int) -> tuple[float, float, tuple[float, float]]:
        """Lateral offset (left of the travel, from the module centres' line) and speed."""
        dx, dy = self.layout.direction(src, dst)
        lx, ly = -dy, dx
        sx, sy = self.layout.module_center(src)
        x, y = self._xy()
        vx, vy = self._velocity()
        return (x - sx) * lx + (y - sy) * ly, vx * lx + vy * ly, (lx, ly)

    def _steer(self, src: int, dst: int, heights: dict[int, float]) -> dict[int, float]:
        """Closed loop: tilt the pass about the travel axis so the object keeps to its lane
        (the centre line, or ``lane_offset_m`` to the left/right for directional passing)."""
        lane = self.config.lane
        offset, speed, (lx, ly) = self._lateral(src, dst)
        centre = {"center": 0.0, "left": lane.offset_m, "right": -lane.offset_m}[
            self.config.direction
        ]
        error = offset - centre
        delta = max(-lane.max_m, min(lane.max_m, lane.kp * error + lane.kd * speed))
        sx, sy = self.layout.module_center(src)
        half = self.layout.pitch_m / 2
        low, high = self.stroke_m
        out = {}
        for actuator, height in heights.items():
            ax, ay = self.layout.actuator_xy(actuator)
            side = ((ax - sx) * lx + (ay - sy) * ly) / half  # +1 left, −1 right
            out[actuator] = min(high, max(low, height + delta * side))
        return out

    def _attempt_closed_loop(
        self, src: int, dst: int, h_max: float, window_s: float
    ) -> Generator[ActuatorRequest, Observation, None]:
        """Speed-regulated slope: grow while the object is slower than the pass speed, back
        off while faster, until it is past the boundary; then brake in ``dst``."""
        cfg = self.config.closed_loop
        dx, dy = self.layout.direction(src, dst)
        rate = h_max / cfg.ramp_time_s
        h = 0.0
        elapsed = 0.0
        crossed = False
        last_pass: dict[int, float] = {}
        far_fraction = cfg.far_side_fraction
        progress: deque[float] = deque(maxlen=max(2, int(round(1.0 / self.period_s))))
        while elapsed < window_s or (
            elapsed < cfg.window_max_factor * window_s
            and len(progress) == progress.maxlen
            and progress[-1] - progress[0] > cfg.progress_min_m
        ):
            progress.append(self._past_boundary(src, dst))
            vx, vy = self._velocity()
            along = vx * dx + vy * dy
            if along < cfg.pass_speed_mps:
                h = min(h_max, h + rate * self.period_s)
            elif along > 2.0 * cfg.pass_speed_mps:
                h *= 0.5
            else:
                h = max(0.0, h - 0.5 * rate * self.period_s)
            # stuck in the valley along the boundary (a slider, a long object): deepen the
            # destination side until the slope runs on past the boundary
            near = self._past_boundary(src, dst) > -(self.task.obj.footprint_radius_m + 0.03)
            if near and self._speed() < 0.02:
                far_fraction = min(cfg.far_side_max_fraction, far_fraction + 0.05)
            heights = self._steer(
                src, dst, self._pass_heights(src, dst, h, far_side_m=-far_fraction * h)
            )
            last_pass = heights
            yield from self._step("pass", heights)
            elapsed += self.period_s
            if self._past_boundary(src, dst) >= cfg.handover_margin_m:
                crossed = True
                break
        if not crossed:
            yield from self._hold_level(1.0)
            return
        yield from self._catch(dst, last_pass)

    def _catch(
        self, dst: int, last_pass: Mapping[int, float]
    ) -> Generator[ActuatorRequest, Observation, None]:
        """The hand-over to ``dst`` after a closed-loop crossing: brake (blended in from the
        pass's ``last_pass`` heights when ``handover_blend_s`` is set), then position."""
        cfg = self.config.closed_loop
        self._event("handover", f"{self.name} crossed into M{dst}; braking", module=dst)
        # brake: a pure damper on the destination (tilt against the velocity), then position
        # control towards the destination's centre (or the task's target when it is there)
        brake = PositionController(
            self.layout,
            dst,
            self.gains.model_copy(
                update={"kp": 0.0, "ki": 0.0, "kd": cfg.brake_gain, "derivative_filter_s": 0.0}
            ),
            period_s=self.period_s,
            stroke_m=self.stroke_m,
            seed=self.seed * 1000 + dst + 500,
            stuck_m=self.dead.stuck_m,
        )
        elapsed = 0.0
        blend_steps = int(round(cfg.handover_blend_s / self.period_s))
        k = 0
        while elapsed < cfg.catch_time_s and (
            self._speed() > cfg.brake_until_mps or k < blend_steps
        ):
            step = brake.step(self._xy(), self._xy())
            k += 1
            commands = step.commands
            if k <= blend_steps:  # bumpless: from the pass's last heights into the brake's
                commands = _blended(last_pass, commands, k / (blend_steps + 1))
            yield from self._step("catch", commands)
            elapsed += self.period_s
        catch_target = (
            self.task.target if dst == self.target_module else self.layout.module_center(dst)
        )
        controller = self._controller(dst)
        controller.reset()
        elapsed = 0.0
        while elapsed < cfg.catch_time_s:
            yield from self._position(dst, catch_target, "catch")
            elapsed += self.period_s
            if elapsed >= 1.0 and self._speed() < 0.03:
                break

    def _hop(self, src: int, dst: int) -> Generator[ActuatorRequest, Observation, int]:
        """Pass src → dst with retries; return the module the object ends in."""
        if self.config.mode == "timed":
            attempts = retry_schedules(self.schedule, self.config.retry)
        else:
            first = PassingSchedule(
                h_raise_m=min(self.config.closed_loop.h_raise_m, self.config.retry.h_max_m),
                t_raise_s=self.config.closed_loop.window_s,
                t_settle_s=self.config.closed_loop.catch_time_s,
            )
            attempts = retry_schedules(first, self.config.retry)
        for attempt, schedule in enumerate(attempts):
            if attempt > 0:
                self.retries += 1
                self._event(
                    "retry",
                    f"retry {attempt} of M{src}->M{dst} with h_raise={schedule.h_raise_m:.3f} m, "
                    f"t_raise={schedule.t_raise_s:.2f} s",
                    src=src,
                    dst=dst,
                    h_raise_m=schedule.h_raise_m,
                    t_raise_s=schedule.t_raise_s,
                )
                if self.config.centring.enabled:
                    yield from self._centre(src)
            self._event(
                "pass_start",
                f"passing M{src}->M{dst} ({self.config.mode}, {self.config.direction})",
                src=src,
                dst=dst,
                attempt=attempt,
                h_raise_m=schedule.h_raise_m,
                t_raise_s=schedule.t_raise_s,
            )
            if self.config.mode == "timed":
                yield from self._attempt_timed(src, dst, schedule)
            else:
                yield from self._attempt_closed_loop(
                    src, dst, schedule.h_raise_m, schedule.t_raise_s
                )
            module = self._module_now()
            self._event(
                "pass_end",
                f"M{src}->M{dst}: object in M{module}",
                src=src,
                dst=dst,
                module=module,
                reached=module == dst,
            )
            if module == dst:
                self.transfers += 1
                return module
            if module != src:
                return module
        self._event(
            "failed",
            f"M{src}->M{dst} failed after {self.config.retry.max_retries} retries",
            outcome="retries_exhausted",
        )
        raise _Finished("retries_exhausted")

    def _dead_end(self, message: str) -> _Finished:
        self._event("failed", message, outcome="actuator_dead", actuators=list(self.dead.ids))
        return _Finished("actuator_dead")

    def _route(self, module: int) -> list[int]:
        """The route from ``module``; an ``actuator_dead`` end when the dead actuators leave
        none, or leave the target module unable to position."""
        target = self.target_module
        if not self.dead.can_position(target):
            raise self._dead_end(
                f"M{target} cannot position {self.name}: its corners "
                f"{actuator_names(self.dead.corners(target))} are dead"
            )
        try:
            return self.router.route(self.layout, module, target)
        except RouteBlockedError as err:
            raise self._dead_end(str(err)) from None

    def _reach(self) -> Generator[ActuatorRequest, Observation, None]:
        self._routing = True
        while True:
            try:
                if (yield from self._route_and_pass()):
                    return
            except _Reroute:
                continue  # an actuator died: a new route from where the object is now
            self.replans += 1
            self._event("replan", f"{self.name} is in M{self._module_now()}; planning again")
            if self.replans > self.config.max_replans:
                self._event("failed", "too many replans", outcome="replans_exhausted")
                raise _Finished("replans_exhausted")

    def _route_and_pass(self) -> Generator[ActuatorRequest, Observation, bool]:
        """One route from here, hop by hop, then the final positioning; True when settled."""
        route = self._route(self._module_now())
        self._event("route", "route " + " -> ".join(f"M{m}" for m in route), modules=list(route))
        for src, dst in itertools.pairwise(route):
            if self.config.centring.enabled:
                yield from self._centre(src)
            module = yield from self._hop(src, dst)
            if module != dst:
                return False
        return (yield from self._final_positioning())

    def run(self) -> ProgramGen:
        """The program: yields requests, receives observations, returns the result."""
        first = yield self._request("hold", {})
        outcome: Outcome = "reached"
        try:
            self._take(first)
            if not first.objects[self.name].valid:
                yield from self._step("hold", {})
            yield from self._reach()
            self._event(
                "reached", f"{self.name} settled within {self.config.success.threshold_m} m"
            )
        except _Finished as finished:
            outcome = finished.outcome
        return self._result(outcome)

    def _result(self, outcome: Outcome) -> ReachResult:
        assert self._obs is not None and self._t0 is not None
        pose = self._obs.objects[self.name]
        final: tuple[float, float] | None = pose.xy
        error: float | None = None
        if final is not None and all(math.isfinite(v) for v in final):
            error = math.hypot(final[0] - self.task.target[0], final[1] - self.task.target[1])
        else:
            final = None
        return ReachResult(
            object_name=self.name,
            success=outcome == "reached",
            outcome=outcome,
            final_error_m=error,
            final_position=final,
            time_s=self._obs.time_s - self._t0,
            modules_visited=list(self.visited),
            transfers=self.transfers,
            retries=self.retries,
            replans=self.replans,
            start=self.task.start,
            target=self.task.target,
            reason=next((e.message for e in reversed(self.events) if e.kind == "failed"), "")
            if outcome != "reached"
            else "",
        )

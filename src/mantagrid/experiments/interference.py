"""Influence on a neighbouring module's object (paper §IV-E, Table II), and beyond 2x2.

A sphere is manipulated on an *active* module while a stationary object (sphere or puck)
rests near the centre of a *passive* module that shares one or two actuators with it (every
object within ``PLACEMENT_JITTER_M`` of its module's centre, drawn from the seed). Every
control step the active program's request is taken, a compensation strategy
(:mod:`mantagrid.control.compensation`) fills in the passive modules' free actuators, and
the merged commands go to the platform. See ``docs/interference.md``.

Scenarios on 2x2 (the paper's Fig. "spatial configurations"):

* ``target_adjacent`` (a): target reaching on M0, a tour of the module's axes
  (:data:`TARGET_TOUR`: 0.1 m from the centre towards M2, back, 0.1 m towards M1, back);
  passive object on M2 (shares A3, A4).
* ``target_diagonal`` (b): the same, passive object on M3 (shares A4); no paper strategy.

  Why a tour along the axes: a tilt along an axis moves both shared actuators of the
  edge-adjacent module and one of the diagonal module's, so on planar (bilinear) modules the
  adjacent passive centre gets sqrt(2) times the diagonal one's slope. A reach along the
  diagonal towards A4 (our first design) moves A4 alone, and gives both passive modules the
  same slope by symmetry: it cannot show the difference the paper reports.
* ``passing_perpendicular`` (c): the sphere is passed M0 → M1 (timed, the paper's
  Algorithm 1, through the reach program: pass, settle, position control in M1); passive on
  M2. The pass raises A0, A3 and lowers A1, A4: one shared actuator of M2 rises.
* ``passing_opposite`` (d): the sphere is passed "outward from M0", away from M2 (+y, off
  the 2x2 grid) by an open-loop slope (:func:`slope_program`): A3, A4 (both shared with M2)
  rise by ``h_raise``, A0, A1 fall by ``h_raise`` (the sphere's schedule, 0.05 m, 0.9 s,
  settle 3 s); passive on M2.
* ``passing_perpendicular_h0.10`` and ``passing_opposite_h0.15``: open-loop slopes as in (c)
  and (d) at 0.10 and 0.15 m, where our fabric starts to show the interference.
* ``target_adjacent_far`` / ``target_diagonal_far``: the tour at 0.18 m from the centre.
* ``still_adjacent`` / ``still_diagonal``: nothing moves for ``STILL_S`` (the noise floor).

Every trial holds the platform level for ``SETTLE_S`` after placing the objects; the
measurement and the active programs start after it.

Strategies per scenario: ``none``, the paper's (``stabilise`` for target reaching, ``mirror``
perpendicular, ``full-mirror`` and ``half-mirror`` opposite; applied to the passive
object's module only, as the paper does) and ``level`` (ours, on every module sharing an
actuator with an active one, the occupied module weighted). Three repeats (seeds) each, for
the sphere and the puck.

Beyond 2x2 (without ``--quick``, or with ``--grid 3x3`` / ``--grid 1x4``; one seed):

* ``3x3``: a passive sphere on the centre module M4 while each edge neighbour (M1, M3, M5,
  M7) reaches 0.1 m towards M4; two at once: M1 and M7 towards M4, M1 and M7 the same way
  (tilting M4, which then has no free actuator), M1 and M3 towards M4; ``none`` and
  ``level``.
* ``1x4``: attenuation with distance: target reaching on M0 (0.1 m towards M1), and a 0.10 m
  slope out of M0 (away from M1), with passive spheres on M1, M2 and M3 (1, 2, 3 modules
  away); ``none``, ``level``, ``level`` with ``rings=2`` and with ``rings=2, contain``.

Metrics of a passive object, from its true (simulated) position ``p(t)`` at every control
step of the manipulation (from its start to the end of the active program, at most the
scenario's ``max_sim_s``), with ``d(t) = |p(t) - p(0)|`` in the plane:

* ``rmse``: ``sqrt(mean d(t)^2)`` (the paper's RMSE_xy, "average displacement over the
  manipulation duration");
* ``d_max``: ``max d(t)``; ``d_final``: ``d`` at the last step (drift left when the
  manipulation ends);
* ``lost``: it left its module at some step (``off_platform``: it left the workspace; its
  metrics are then not counted in the means);
* ``ΔRMSE``: ``100 (RMSE_none - RMSE_strategy) / RMSE_none`` on the means over repeats.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Generator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from mantagrid.control.compensation import Compensation, compensated_commands, get_strategy
from mantagrid.control.passing import (
    PassingSchedule,
    directional_passing_commands,
    timed_schedule_for,
)
from mantagrid.control.position import gains_for
from mantagrid.errors import ExperimentError
from mantagrid.experiments.base import (
    ExperimentOptions,
    ExperimentReport,
    Trial,
    command_line,
    fmt,
    mean,
    on_backend,
    paper_reference,
    run_trials,
    trial_backend,
    write_table,
)
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec, resolve_object, with_name
from mantagrid.platform.base import Observation, PlacedObject, Scene, commands_from_mapping
from mantagrid.runtime.reach import ActuatorRequest, ReachConfig, ReachProgram, ReachTask

NAME = "interference"
ACTIVE_OBJECT = "sphere"
PASSIVE_OBJECTS = ("sphere", "puck")
REPEATS = 3
BEYOND_REPEATS = 1
"""Seeds of the 3x3 and 1x4 scenarios (the full run stays under 15 minutes on 1 core)."""
MAX_SIM_S = 15.0
"""The longest manipulation of a scenario, unless the scenario says otherwise (tours)."""
MEASURABLE_RMSE_M = 1e-4
"""Below 0.1 mm without compensation a percentage reduction means nothing: reported as —."""
RAMP_S = 0.5
"""Open-loop slopes rise and fall linearly over this time (not as steps, which launch light
objects off the fast simulated actuators: time constant 0.05 s)."""
PLACEMENT_JITTER_M = 0.01
"""Repeats differ by the seed: every object starts within this distance of its module's
centre (uniform in a disc), and the seed drives the controllers' dither and the tracker."""
SETTLE_S = 2.0
"""Level hold after placement, before the manipulation and the measurement start: a sphere
placed off its module's sag bottom rolls up to 4.5 mm in the first second (measured), which
is not interference."""
STILL_S = 12.0
"""The ``still_*`` scenarios hold the platform level this long (about a target tour)."""
REACH_OFFSET_M = 0.1
FAR_TOUR_OFFSET_M = 0.18
"""The far tours (``target_*_far``): waypoints 0.18 m from the centre, 7 cm inside the
module's edges, so that the controller tilts further (shared actuators up to about 0.09 m
instead of 0.045 m)."""
TOUR_MAX_SIM_S = 30.0


def _tour(offset_m: float) -> tuple[tuple[float, float], ...]:
    """Waypoints from 2x2 M0's centre: towards M2 (-y), back, towards M1 (+x), back."""
    return ((0.0, -offset_m), (0.0, 0.0), (offset_m, 0.0), (0.0, 0.0))


TARGET_TOUR = _tour(REACH_OFFSET_M)
"""Target reaching on 2x2 M0 (the paper's scenarios a and b)."""

TaskKind = Literal["reach", "tour", "pass", "slope", "still"]
Protect = Literal["object", "ring"]


# ------------------------------------------------------------------------------ scenarios
@dataclass(frozen=True)
class ActiveTask:
    """What the active object does: ``reach`` a point ``offset`` from its module's centre,
    ``tour`` the ``waypoints`` (offsets from the centre, one reach after the other),
    stay ``still`` (the platform held level for :data:`STILL_S`: the noise floor),
    ``pass`` to module ``dst`` (the reach program, timed mode: centre, pass, settle, position
    control in ``dst``), or an open-loop ``slope`` (:func:`slope_program`) towards ``dst`` or,
    without ``dst``, out of the grid in the unit step ``offset``."""

    kind: TaskKind
    module: int
    offset: tuple[float, float] = (0.0, 0.0)
    dst: int | None = None
    h_raise_m: float | None = None
    """Passing height (default: the active object's timed schedule)."""
    waypoints: tuple[tuple[float, float], ...] = ()

    def schedule(self) -> PassingSchedule:
        base = timed_schedule_for(ACTIVE_OBJECT)
        return base if self.h_raise_m is None else replace(base, h_raise_m=self.h_raise_m)


@dataclass(frozen=True)
class StrategyChoice:
    """A strategy as run: a label, the registry name and parameters, and what it protects
    (``object``: the passive objects' modules, as the paper; ``ring``: every neighbour)."""

    label: str
    name: str
    params: Mapping[str, Any] = field(default_factory=dict)
    protect: Protect = "ring"

    def build(self) -> Compensation:
        return get_strategy(self.name, **dict(self.params))


NONE = StrategyChoice("none", "none")
LEVEL = StrategyChoice("level", "level")
LEVEL_R2 = StrategyChoice("level-r2", "level", {"rings": 2})
LEVEL_R2C = StrategyChoice("level-r2c", "level", {"rings": 2, "contain": True})
STRATEGY_CHOICES: dict[str, StrategyChoice] = {
    c.label: c
    for c in (
        NONE,
        StrategyChoice("stabilise", "stabilise", protect="object"),
        StrategyChoice("mirror", "mirror", protect="object"),
        StrategyChoice("full-mirror", "full-mirror", protect="object"),
        StrategyChoice("half-mirror", "half-mirror", protect="object"),
        LEVEL,
        LEVEL_R2,
        LEVEL_R2C,
    )
}


@dataclass(frozen=True)
class Scenario:
    key: str
    grid: str
    active: tuple[ActiveTask, ...]
    passive_modules: tuple[int, ...]
    strategies: tuple[str, ...]
    """Labels in :data:`STRATEGY_CHOICES`; the first is the baseline (``none``)."""
    paper: tuple[str, ...] = ()
    """The paper's strategies for this scenario (the "Full Compensation" columns)."""
    objects: tuple[str, ...] = PASSIVE_OBJECTS
    paper_row: str | None = None
    """The row of the paper's Table II this scenario is compared with."""
    max_sim_s: float = MAX_SIM_S


def _toward(layout: Layout, src: int, dst: int) -> tuple[float, float]:
    (sx, sy), (dx, dy) = layout.module_center(src), layout.module_center(dst)
    norm = math.hypot(dx - sx, dy - sy)
    return (REACH_OFFSET_M * (dx - sx) / norm, REACH_OFFSET_M * (dy - sy) / norm)


def _target_pair(suffix: str, task: ActiveTask) -> tuple[Scenario, Scenario]:
    """Target reaching on 2x2 M0 with the passive object on the edge-adjacent M2 (the
    paper's (a), with its ``stabilise``) and on the diagonal M3 (b)."""
    adjacent = Scenario(
        f"target_adjacent{suffix}",
        "2x2",
        (task,),
        (2,),
        ("none", "stabilise", "level"),
        ("stabilise",),
        paper_row="target_adjacent",
        max_sim_s=TOUR_MAX_SIM_S,
    )
    diagonal = Scenario(
        f"target_diagonal{suffix}",
        "2x2",
        (task,),
        (3,),
        ("none", "level"),
        paper_row="target_diagonal",
        max_sim_s=TOUR_MAX_SIM_S,
    )
    return adjacent, diagonal


def _scenarios() -> dict[str, Scenario]:
    tour_m0 = ActiveTask("tour", 0, waypoints=TARGET_TOUR)
    far_m0 = ActiveTask("tour", 0, waypoints=_tour(FAR_TOUR_OFFSET_M))
    three = Layout(3, 3)
    out = [
        *_target_pair("", tour_m0),
        Scenario("still_adjacent", "2x2", (ActiveTask("still", 0),), (2,), ("none",)),
        Scenario("still_diagonal", "2x2", (ActiveTask("still", 0),), (3,), ("none",)),
        *_target_pair("_far", far_m0),
        Scenario(
            "passing_perpendicular",
            "2x2",
            (ActiveTask("pass", 0, dst=1),),
            (2,),
            ("none", "mirror", "level"),
            ("mirror",),
            paper_row="passing_perpendicular",
        ),
        Scenario(
            "passing_opposite",
            "2x2",
            (ActiveTask("slope", 0, (0.0, 1.0)),),
            (2,),
            ("none", "full-mirror", "half-mirror", "level"),
            ("full-mirror", "half-mirror"),
            paper_row="passing_opposite",
        ),
        Scenario(
            "passing_perpendicular_h0.10",
            "2x2",
            (ActiveTask("slope", 0, dst=1, h_raise_m=0.10),),
            (2,),
            ("none", "mirror", "level"),
            ("mirror",),
            paper_row="passing_perpendicular",
        ),
        Scenario(
            "passing_opposite_h0.15",
            "2x2",
            (ActiveTask("slope", 0, (0.0, 1.0), h_raise_m=0.15),),
            (2,),
            ("none", "full-mirror", "half-mirror", "level"),
            ("full-mirror", "half-mirror"),
            paper_row="passing_opposite",
        ),
    ]
    for m in (1, 3, 5, 7):
        out.append(
            Scenario(
                f"3x3_from_M{m}",
                "3x3",
                (ActiveTask("reach", m, _toward(three, m, 4)),),
                (4,),
                ("none", "level"),
                objects=("sphere",),
            )
        )
    out.append(
        Scenario(
            "3x3_from_M1+M7",
            "3x3",
            tuple(ActiveTask("reach", m, _toward(three, m, 4)) for m in (1, 7)),
            (4,),
            ("none", "level"),
            objects=("sphere",),
        )
    )
    away = tuple(-v for v in _toward(three, 7, 4))
    out.append(
        Scenario(
            "3x3_M1+M7_same_way",
            "3x3",
            (
                ActiveTask("reach", 1, _toward(three, 1, 4)),
                ActiveTask("reach", 7, (away[0], away[1])),
            ),
            (4,),
            ("none", "level"),
            objects=("sphere",),
        )
    )
    out.append(
        Scenario(
            "3x3_from_M1+M3",
            "3x3",
            tuple(ActiveTask("reach", m, _toward(three, m, 4)) for m in (1, 3)),
            (4,),
            ("none", "level"),
            objects=("sphere",),
        )
    )
    out.append(
        Scenario(
            "attenuation_reach_1x4",
            "1x4",
            (ActiveTask("reach", 0, (REACH_OFFSET_M, 0.0)),),
            (1, 2, 3),
            ("none", "level", "level-r2", "level-r2c"),
            objects=("sphere",),
        )
    )
    out.append(
        Scenario(
            "attenuation_pass_1x4",
            "1x4",
            (ActiveTask("slope", 0, (-1.0, 0.0), h_raise_m=0.10),),
            (1, 2, 3),
            ("none", "level", "level-r2", "level-r2c"),
            objects=("sphere",),
        )
    )
    return {s.key: s for s in out}


SCENARIOS: dict[str, Scenario] = _scenarios()
PAPER_SCENARIOS = tuple(k for k, s in SCENARIOS.items() if s.paper_row is not None)
QUICK_SCENARIOS = (
    "target_adjacent",
    "passing_perpendicular",
    "3x3_from_M1",
    "3x3_from_M1+M7",
    "attenuation_pass_1x4",
)
GRIDS = ("2x2", "3x3", "1x4")


def trials(options: ExperimentOptions) -> list[Trial]:
    """2x2 by default (plus 3x3 and 1x4 without ``--quick``); ``--grid`` picks one grid."""
    if options.grid is not None and options.grid not in GRIDS:
        raise ExperimentError(
            f"the {NAME} experiment has scenarios on {', '.join(GRIDS)}, not {options.grid}"
        )
    grids = [options.grid] if options.grid else (["2x2"] if options.quick else list(GRIDS))
    out = []
    for scenario in SCENARIOS.values():
        if scenario.grid not in grids:
            continue
        if options.quick and scenario.key not in QUICK_SCENARIOS:
            continue
        objects = ("sphere",) if options.quick else scenario.objects
        strategies = (
            [s for s in scenario.strategies if s != "half-mirror"]
            if options.quick
            else scenario.strategies
        )
        for obj in objects:
            for label in strategies:
                repeats = REPEATS if scenario.grid == "2x2" else BEYOND_REPEATS
                for seed in range(1 if options.quick else repeats):
                    out.append(
                        Trial(
                            f"{scenario.key}-{obj}-{label}-s{seed}",
                            {"scenario": scenario.key, "object": obj, "strategy": label},
                            seed,
                            definition(scenario, STRATEGY_CHOICES[label]),
                        )
                    )
    return on_backend(out, options.backend)


def definition(scenario: Scenario, choice: StrategyChoice) -> str:
    """A fingerprint of a trial's scenario and strategy (and the constants every trial uses),
    so that rows stored before a scenario changed are not reused."""
    text = repr((scenario, choice, PLACEMENT_JITTER_M, RAMP_S, ACTIVE_OBJECT, SETTLE_S, STILL_S))
    return hashlib.sha1(text.encode()).hexdigest()[:12]


# ------------------------------------------------------------------------------ programs
Program = Generator[ActuatorRequest, Observation, str]


def slope_program(
    layout: Layout,
    task: ActiveTask,
    schedule: PassingSchedule,
    period_s: float = 0.1,
    ramp_s: float = RAMP_S,
) -> Program:
    """An open-loop pass (Algorithm 1, "timed"), the same whatever the objects do: hold
    level 0.5 s, ramp the passing slope up over ``ramp_s``, hold it for ``t_raise``, ramp it
    down over ``ramp_s``, hold level for ``t_settle``.

    With ``task.dst`` the slope is the pass from ``task.module`` to ``dst`` (both modules
    commanded); without, it is a pass *out of the grid* in the unit step ``task.offset``: the
    module's trailing edge rises by ``h_raise`` and its leading edge falls by ``h_raise``."""
    h = schedule.h_raise_m
    if task.dst is not None:
        full = directional_passing_commands(layout, task.module, task.dst, h)
        involved = set(layout.actuators_of(task.module)) | set(layout.actuators_of(task.dst))
        slope = {a: float(full[a]) for a in sorted(involved)}
    else:
        cx, cy = layout.module_center(task.module)
        slope = {}
        for a in layout.actuators_of(task.module):
            ax, ay = layout.actuator_xy(a)
            behind = (ax - cx) * task.offset[0] + (ay - cy) * task.offset[1] < 0
            slope[a] = h if behind else -h
    level = dict.fromkeys(slope, 0.0)
    ramp = max(1, round(ramp_s / period_s))
    yield ActuatorRequest("hold", level)
    for _ in range(max(1, round(0.5 / period_s))):
        yield ActuatorRequest("settle", level)
    for k in range(1, ramp + 1):
        yield ActuatorRequest("pass", {a: v * k / ramp for a, v in slope.items()})
    for _ in range(max(1, round(schedule.t_raise_s / period_s))):
        yield ActuatorRequest("pass", slope)
    for k in range(ramp - 1, -1, -1):
        yield ActuatorRequest("pass", {a: v * k / ramp for a, v in slope.items()})
    for _ in range(max(1, round(schedule.t_settle_s / period_s))):
        yield ActuatorRequest("settle", level)
    return "passed"


def _reach_program(
    layout: Layout,
    task: ActiveTask,
    spec: ObjectSpec,
    start: tuple[float, float],
    seed: int,
    stroke: tuple[float, float],
) -> Program:
    cx, cy = layout.module_center(task.module)
    if task.kind == "reach":
        target = (cx + task.offset[0], cy + task.offset[1])
        config = ReachConfig(gains=gains_for(ACTIVE_OBJECT), timeout_s=MAX_SIM_S)
    else:
        assert task.dst is not None
        target = layout.module_center(task.dst)
        config = ReachConfig(
            mode="timed",
            gains=gains_for(ACTIVE_OBJECT),
            schedule=task.schedule(),
            timeout_s=MAX_SIM_S,
        )
    program = ReachProgram(
        layout, ReachTask(spec, start, target), config, stroke_m=stroke, seed=seed
    )
    result = yield from program.run()
    return result.outcome


def still_program(layout: Layout, module: int, period_s: float = 0.1) -> Program:
    """Nothing happens: the active module held level for :data:`STILL_S` (the others are
    level too, by the strategy ``none``)."""
    level = dict.fromkeys(layout.actuators_of(module), 0.0)
    for _ in range(max(1, round(STILL_S / period_s)) + 1):
        yield ActuatorRequest("hold", level)
    return "still"


def _tour_program(
    layout: Layout,
    task: ActiveTask,
    spec: ObjectSpec,
    start: tuple[float, float],
    seed: int,
    stroke: tuple[float, float],
    timeout_s: float,
) -> Program:
    """Reach the waypoints one after the other; each leg is a fresh reach program that takes
    over the last observation (no idle step between legs). Ends at the first leg that fails."""
    cx, cy = layout.module_center(task.module)
    config = ReachConfig(gains=gains_for(ACTIVE_OBJECT), timeout_s=timeout_s)
    obs: Observation | None = None
    here = start
    for k, (ox, oy) in enumerate(task.waypoints):
        target = (cx + ox, cy + oy)
        leg = ReachProgram(
            layout, ReachTask(spec, here, target), config, stroke_m=stroke, seed=seed + 1000 * k
        ).run()
        request = next(leg)
        while True:
            if obs is None:
                obs = yield request
            try:
                request = leg.send(obs)
            except StopIteration as stop:
                result = stop.value
                break
            obs = None
        if result.outcome != "reached":
            return str(result.outcome)
        here = target
    return "reached"


def _jittered(xy: tuple[float, float], rng: np.random.Generator) -> tuple[float, float]:
    radius = PLACEMENT_JITTER_M * math.sqrt(rng.uniform())
    angle = rng.uniform(0.0, 2 * math.pi)
    return (xy[0] + radius * math.cos(angle), xy[1] + radius * math.sin(angle))


def covered_modules(layout: Layout, heights: Mapping[int, float]) -> set[int]:
    """Modules all four of whose actuators a request commands."""
    return {m for m in range(layout.n_modules) if all(a in heights for a in layout.actuators_of(m))}


# ------------------------------------------------------------------------------ metrics
def displacement_metrics(track: np.ndarray) -> dict[str, float]:
    """RMSE_xy, d_max and d_final of an (N, 2) track against its first point."""
    d = np.hypot(track[:, 0] - track[0, 0], track[:, 1] - track[0, 1])
    return {
        "rmse": float(np.sqrt(np.mean(d**2))),
        "d_max": float(np.max(d)),
        "d_final": float(d[-1]),
    }


def _distance(layout: Layout, module: int, active: Sequence[int]) -> int:
    r, c = layout.module_rc(module)
    return min(
        max(abs(r - layout.module_rc(m)[0]), abs(c - layout.module_rc(m)[1])) for m in active
    )


# ------------------------------------------------------------------------------ one trial
def run_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    """Simulate one scenario with one strategy; return the passive objects' metrics."""
    from mantagrid.logs import RunWriter
    from mantagrid.platform.registry import create_platform

    scenario = SCENARIOS[trial.params["scenario"]]
    choice = STRATEGY_CHOICES[trial.params["strategy"]]
    strategy = choice.build()
    layout = Layout.from_grid(scenario.grid)
    active_spec = resolve_object(ACTIVE_OBJECT)
    passive_spec = resolve_object(trial.params["object"])
    actives = [with_name(active_spec, f"active-M{t.module}") for t in scenario.active]
    passives = [with_name(passive_spec, f"passive-M{m}") for m in scenario.passive_modules]
    rng = np.random.default_rng(trial.seed)
    starts = [
        _jittered(layout.module_center(m), rng)
        for m in (*(t.module for t in scenario.active), *scenario.passive_modules)
    ]
    placed = [
        PlacedObject(spec, *xy) for spec, xy in zip([*actives, *passives], starts, strict=True)
    ]
    protect = scenario.passive_modules if choice.protect == "object" else None
    run_config = {
        "experiment": NAME,
        "scenario": scenario.key,
        "grid": scenario.grid,
        "active": [
            {
                "kind": t.kind,
                "module": t.module,
                "offset": list(t.offset),
                "dst": t.dst,
                **({"waypoints": [list(w) for w in t.waypoints]} if t.waypoints else {}),
            }
            for t in scenario.active
        ],
        "active_object": active_spec.to_dict(),
        "passive_object": passive_spec.to_dict(),
        "passive_modules": list(scenario.passive_modules),
        "compensation": {
            "label": choice.label,
            **strategy.describe(),
            "protect": "passive object modules" if protect else "every neighbour of an active",
        },
        "max_sim_s": scenario.max_sim_s,
    }
    tracks: list[list[tuple[float, float]]] = [[] for _ in passives]
    times: list[float] = []
    outcomes: list[str] = []
    platform = create_platform(trial_backend(trial), layout)
    with (
        RunWriter(
            root=runs_dir, name=f"{NAME}-{trial.key}", config=run_config, seed=trial.seed
        ) as writer,
        platform,
    ):
        stroke = (platform.limits.lower_m, platform.limits.upper_m)
        programs: list[Program] = []
        for spec, task, start in zip(actives, scenario.active, starts, strict=False):
            if task.kind == "slope":
                programs.append(
                    slope_program(layout, task, task.schedule(), platform.control_period_s)
                )
            elif task.kind == "still":
                programs.append(still_program(layout, task.module, platform.control_period_s))
            elif task.kind == "tour":
                programs.append(
                    _tour_program(layout, task, spec, start, trial.seed, stroke, scenario.max_sim_s)
                )
            else:
                programs.append(_reach_program(layout, task, spec, start, trial.seed, stroke))
        obs = platform.reset(Scene(tuple(placed), seed=trial.seed))
        level = commands_from_mapping(layout, {})
        for _ in range(int(round(SETTLE_S / platform.control_period_s))):
            obs = platform.apply(level)  # objects come to rest before p(0) is taken
        for program in programs:
            next(program)
        last_active = [{t.module} for t in scenario.active]
        running = [True] * len(programs)
        outcomes = ["cut"] * len(programs)

        def record() -> None:
            truth = platform.true_positions()
            times.append(obs.time_s)
            for k, spec in enumerate(passives):
                tracks[k].append((float(truth[spec.name][0]), float(truth[spec.name][1])))

        record()
        for _ in range(int(round(scenario.max_sim_s / platform.control_period_s))):
            heights: dict[int, float] = {}
            active: set[int] = set()
            for i, program in enumerate(programs):
                if not running[i]:
                    continue
                try:
                    request = program.send(obs)
                except StopIteration as stop:
                    running[i] = False
                    outcomes[i] = str(stop.value)
                    continue
                last_active[i] = covered_modules(layout, request.heights) or last_active[i]
                heights.update(request.heights)
                active |= last_active[i]
            if not any(running):
                break
            merged = compensated_commands(
                strategy,
                layout,
                active,
                heights,
                # an active object pushed into a protected module makes it active
                passive=None if protect is None else [m for m in protect if m not in active],
                stroke_m=stroke,
                occupied=scenario.passive_modules,
            )
            commands = commands_from_mapping(layout, merged)
            obs = platform.apply(commands)
            writer.log_step(obs, commands)
            for event in obs.events:
                writer.log_event(event.kind, event.message, time_s=event.time_s, **event.data)
            record()
        summary = _passive_summary(layout, scenario, passives, tracks)
        writer.write_summary({"active_outcomes": outcomes, "passive": summary})
        run_dir = writer.path
    first = summary[0]
    return {
        **trial.params,
        "grid": scenario.grid,
        "strategy_config": run_config["compensation"],
        "active_outcomes": outcomes,
        "duration_s": times[-1] - times[0],
        **{k: first[k] for k in ("rmse", "d_max", "d_final", "lost", "off_platform")},
        "passive": summary,
        "run_dir": str(run_dir),
    }


def _passive_summary(
    layout: Layout,
    scenario: Scenario,
    passives: Sequence[ObjectSpec],
    tracks: Sequence[Sequence[tuple[float, float]]],
) -> list[dict[str, Any]]:
    out = []
    active_modules = [t.module for t in scenario.active]
    for spec, module, track in zip(passives, scenario.passive_modules, tracks, strict=True):
        arr = np.array(track, dtype=float)
        modules = [layout.module_at(float(x), float(y)) for x, y in arr]
        off = any(m is None for m in modules)
        metrics: dict[str, float | None] = dict(displacement_metrics(arr))
        if off:
            metrics = dict.fromkeys(metrics, None)
        out.append(
            {
                "name": spec.name,
                "module": module,
                "distance": _distance(layout, module, active_modules),
                **metrics,
                "lost": any(m != module for m in modules),
                "off_platform": off,
                "track": arr[:: max(1, len(arr) // 150)].round(4).tolist(),
            }
        )
    return out


# ------------------------------------------------------------------------------ tables
def _group(rows: Sequence[Mapping[str, Any]], scenario: str, obj: str, label: str) -> list[Any]:
    return [
        r
        for r in rows
        if r["scenario"] == scenario and r["object"] == obj and r["strategy"] == label
    ]


def summarise(rows: Sequence[Mapping[str, Any]], passive_index: int = 0) -> list[dict[str, Any]]:
    """Means over repeats per (scenario, object, strategy), with ΔRMSE against ``none``."""
    out = []
    keys = sorted(
        {(r["scenario"], r["object"], r["strategy"]) for r in rows},
        key=lambda k: (list(SCENARIOS).index(k[0]), k[1], _strategy_order(k[2])),
    )
    for scenario, obj, label in keys:
        group = [r["passive"][passive_index] for r in _group(rows, scenario, obj, label)]
        base = [r["passive"][passive_index] for r in _group(rows, scenario, obj, "none")]
        rmse = mean([g["rmse"] for g in group])
        rmse_none = mean([g["rmse"] for g in base])
        delta = (
            None
            if rmse is None or rmse_none is None or rmse_none < MEASURABLE_RMSE_M or label == "none"
            else 100.0 * (rmse_none - rmse) / rmse_none
        )
        out.append(
            {
                "scenario": scenario,
                "object": obj,
                "strategy": label,
                "passive_module": group[0]["module"],
                "distance": group[0]["distance"],
                "n": len(group),
                "rmse": rmse,
                "rmse_sd": _sd([g["rmse"] for g in group]),
                "d_max": mean([g["d_max"] for g in group]),
                "d_final": mean([g["d_final"] for g in group]),
                "delta_rmse_pct": delta,
                "lost": f"{sum(bool(g['lost']) for g in group)}/{len(group)}",
                "off_platform": f"{sum(bool(g['off_platform']) for g in group)}/{len(group)}",
            }
        )
    return out


def _strategy_order(label: str) -> int:
    return list(STRATEGY_CHOICES).index(label)


def _sd(values: Sequence[float | None]) -> float | None:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.std(finite)) if len(finite) > 1 else None


def _paper_rows() -> dict[tuple[str, str], dict[str, Any]]:
    ref = paper_reference()["interference"]["rows"]
    return {(r["scenario"], r["object"]): r for r in ref}


def _paper_cell(row: Mapping[str, Any] | None, part: str, metric: str) -> Any:
    if row is None:
        return None
    value = row.get(part)
    if isinstance(value, Mapping):
        return value.get(metric)
    return value  # "lost" or None


def _cell(entry: Mapping[str, Any] | None, metric: str) -> Any:
    """A metric of a summary entry; ``lost`` when every repeat left the platform."""
    if not entry:
        return None
    value = entry.get(metric)
    if value is None and str(entry.get("off_platform", "0/")).split("/")[0] not in ("", "0"):
        return "lost"
    return value


def table_two(summary: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The paper's Table II layout: one row per (scenario, object, paper strategy)."""
    paper = _paper_rows()
    by_key = {(s["scenario"], s["object"], s["strategy"]): s for s in summary}
    out = []
    for key in PAPER_SCENARIOS:
        scenario = SCENARIOS[key]
        for obj in scenario.objects:
            none = by_key.get((key, obj, "none"))
            if none is None:
                continue
            level = by_key.get((key, obj, "level"))
            ref = paper.get((scenario.paper_row or key, obj))
            for label in scenario.paper or (None,):
                comp = None if label is None else by_key.get((key, obj, label))
                if label is not None and comp is None:
                    continue
                paper_comp = _paper_cell(ref, "compensated", "rmse")
                if label == "half-mirror" and ref is not None:
                    paper_comp = ref.get("half_mirror_rmse")
                out.append(
                    {
                        "scenario": key,
                        "obj": obj,
                        "none_rmse": _cell(none, "rmse"),
                        "none_d_max": _cell(none, "d_max"),
                        "none_d_fin": _cell(none, "d_final"),
                        "none_lost": none["lost"],
                        "comp": label,
                        "comp_rmse": _cell(comp, "rmse"),
                        "comp_d_max": _cell(comp, "d_max"),
                        "comp_d_fin": _cell(comp, "d_final"),
                        "comp_lost": None if comp is None else comp["lost"],
                        "delta_rmse_pct": None if comp is None else comp["delta_rmse_pct"],
                        "level_rmse": _cell(level, "rmse"),
                        "level_d_max": _cell(level, "d_max"),
                        "level_delta_pct": None if level is None else level["delta_rmse_pct"],
                        "level_lost": None if level is None else level["lost"],
                        "paper_none_rmse": _paper_cell(ref, "none", "rmse"),
                        "paper_comp_rmse": paper_comp,
                        "paper_delta_pct": None if ref is None else ref.get("delta_rmse_pct"),
                    }
                )
    return out


TABLE_TWO_COLUMNS = [
    "scenario",
    "obj",
    "none_rmse",
    "none_d_max",
    "none_d_fin",
    "none_lost",
    "comp",
    "comp_rmse",
    "comp_d_max",
    "comp_d_fin",
    "comp_lost",
    "delta_rmse_pct",
    "level_rmse",
    "level_d_max",
    "level_delta_pct",
    "level_lost",
    "paper_none_rmse",
    "paper_comp_rmse",
    "paper_delta_pct",
]
SUMMARY_COLUMNS = [
    "scenario",
    "object",
    "strategy",
    "passive_module",
    "distance",
    "n",
    "rmse",
    "rmse_sd",
    "d_max",
    "d_final",
    "delta_rmse_pct",
    "lost",
    "off_platform",
]


def beyond_summary(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """3x3 and attenuation: one row per (scenario, strategy, passive object)."""
    out = []
    for key, scenario in SCENARIOS.items():
        if scenario.grid == "2x2":
            continue
        for index in range(len(scenario.passive_modules)):
            scoped = [r for r in rows if r["scenario"] == key]
            if scoped:
                out += summarise(scoped, index)
    return out


def display(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows for the tables: displacements to 0.1 mm (4 decimals, metres), percentages whole."""
    out = []
    for row in rows:
        shown: dict[str, Any] = {}
        for key, value in row.items():
            if isinstance(value, float) and math.isfinite(value):
                shown[key] = f"{value:.0f}" if key.endswith("_pct") else f"{value:.4f}"
            else:
                shown[key] = value
        out.append(shown)
    return out


NEGLIGIBLE_PCT = 5.0
"""A change of RMSE_xy smaller than this (%) is reported as no change."""


def comparison(summary: Sequence[Mapping[str, Any]]) -> str:
    """The paper's trends, checked on our numbers (plain sentences)."""
    by_key = {(s["scenario"], s["object"], s["strategy"]): s for s in summary}
    lines = []
    for obj in PASSIVE_OBJECTS:
        for suffix in ("", "_far"):
            adj = by_key.get((f"target_adjacent{suffix}", obj, "none"))
            diag = by_key.get((f"target_diagonal{suffix}", obj, "none"))
            if adj and diag and adj["rmse"] is not None and diag["rmse"] is not None:
                holds = adj["rmse"] > diag["rmse"]
                lines.append(
                    f"{obj}, target{suffix}: adjacent > diagonal without compensation "
                    f"({fmt(adj['rmse'], 4)} vs {fmt(diag['rmse'], 4)} m): "
                    + ("holds" if holds else "does NOT hold")
                )
        for s in summary:
            if s["object"] != obj or s["strategy"] == "none" or s["delta_rmse_pct"] is None:
                continue
            if s["scenario"] not in PAPER_SCENARIOS:
                continue
            delta = s["delta_rmse_pct"]
            verdict = (
                "reduces"
                if delta >= NEGLIGIBLE_PCT
                else "does NOT change"
                if delta > -NEGLIGIBLE_PCT
                else "INCREASES"
            )
            lines.append(
                f"{obj}, {s['scenario']}: {s['strategy']} {verdict} RMSE_xy "
                f"(ΔRMSE {fmt(delta, 0)}%)"
            )
        for scenario in PAPER_SCENARIOS:
            level = by_key.get((scenario, obj, "level"))
            for label in SCENARIOS[scenario].paper:
                paper = by_key.get((scenario, obj, label))
                if level is None or paper is None:
                    continue
                lines.append(
                    f"{obj}, {scenario}: level {_as_good(level, paper)} {label} "
                    f"(RMSE_xy {_rmse_text(level)} vs {_rmse_text(paper)})"
                )
        for key in ("passing_opposite", "passing_opposite_h0.15"):
            opp = by_key.get((key, obj, "none"))
            if opp:
                lines.append(
                    f"{obj}, {key}: without compensation the object left its module in "
                    f"{opp['lost']} repeats, the platform in {opp['off_platform']} (paper: lost)"
                )
    return "\n".join(lines)


def _rmse_text(entry: Mapping[str, Any]) -> str:
    return "lost" if entry["rmse"] is None else f"{fmt(entry['rmse'], 4)} m"


def _lost_count(entry: Mapping[str, Any]) -> int:
    return int(str(entry["lost"]).split("/")[0])


def _as_good(level: Mapping[str, Any], paper: Mapping[str, Any]) -> str:
    """Whether ``level`` is at least as good as a paper strategy: it keeps the object
    whenever the paper's does, and its RMSE_xy is not larger by more than 0.1 mm."""
    if _lost_count(level) > _lost_count(paper):
        return "is WORSE than"
    if level["rmse"] is None:
        return "is as bad as" if paper["rmse"] is None else "is WORSE than"
    if paper["rmse"] is None or level["rmse"] <= paper["rmse"] + MEASURABLE_RMSE_M:
        return "is at least as good as"
    return "is WORSE than"


# ------------------------------------------------------------------------------ figures
_COLOURS = {
    "none": "#c0392b",
    "stabilise": "#2e86c1",
    "mirror": "#2e86c1",
    "full-mirror": "#2e86c1",
    "half-mirror": "#85c1e9",
    "level": "#27ae60",
    "level-r2": "#145a32",
    "level-r2c": "#8e44ad",
}
_FLOOR_M = 1e-4
"""Bars are drawn on a log scale from 0.1 mm."""
_METRICS = (("rmse", "RMSE$_{xy}$"), ("d_max", "$d_{max}$"), ("d_final", "$d_{final}$"))


def _bars(
    rows: Sequence[Mapping[str, Any]],
    summary: Sequence[Mapping[str, Any]],
    scenarios: Sequence[str],
    path: Path,
    title: str,
) -> Path | None:
    """Paper-style grouped bars: a panel per (scenario, object), bars per strategy, the
    three metrics side by side, ±1 sd over repeats; red crosses where an object was lost."""
    present = [s for s in scenarios if any(r["scenario"] == s for r in summary)]
    objects = [o for o in PASSIVE_OBJECTS if any(r["object"] == o for r in summary)]
    if not present or not objects:
        return None

    from mantagrid.plotting import figure_grid, save_figure

    fig, axes = figure_grid(len(present), len(objects), (4.6 * len(objects), 3.0 * len(present)))
    for i, key in enumerate(present):
        for j, obj in enumerate(objects):
            ax = axes[i][j]
            labels = [s["strategy"] for s in summary if s["scenario"] == key and s["object"] == obj]
            width = 0.8 / max(1, len(labels))
            for k, label in enumerate(labels):
                group = [r["passive"][0] for r in _group(rows, key, obj, label)]
                for m, (metric, _) in enumerate(_METRICS):
                    values = [g[metric] for g in group if g[metric] is not None]
                    x = m + (k - (len(labels) - 1) / 2) * width
                    height = max(_FLOOR_M, float(np.mean(values))) if values else _FLOOR_M
                    sd = float(np.std(values)) if len(values) > 1 else 0.0
                    ax.bar(
                        x,
                        height,
                        width,
                        yerr=[[min(sd, height - _FLOOR_M)], [sd]],
                        color=_COLOURS.get(label, "grey"),
                        label=label if m == 0 else None,
                        capsize=2,
                    )
                    if not values:  # off the platform in every repeat: no numbers
                        ax.plot(x, 0.5, "X", color="red", markersize=9)
                    elif any(g["lost"] for g in group):
                        ax.plot(x, (height + sd) * 1.4, "x", color="red", markersize=7)
            ax.set_xticks(range(len(_METRICS)), [name for _, name in _METRICS])
            ax.set_yscale("log")
            ax.set_ylim(_FLOOR_M, 2.0)
            ax.set_ylabel("displacement (m)")
            ax.set_title(f"{key.replace('_', ' ')}: {obj}", fontsize=9)
            ax.legend(fontsize=7, frameon=False)
    fig.suptitle(
        title + "\n(x: the object left its module in a repeat; X: off the platform in all)",
        fontsize=9,
    )
    return save_figure(fig, path, dpi=130)


def _attenuation_figure(beyond: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Passive displacement against the distance from the active module (1x4), one row of
    panels per disturbance; X at the top: off the platform."""
    rows = [b for b in beyond if b["scenario"].startswith("attenuation")]
    keys = [k for k in SCENARIOS if any(r["scenario"] == k for r in rows)]
    if not keys:
        return None

    from mantagrid.plotting import figure_grid, save_figure

    fig, axes = figure_grid(len(keys), 2, (9.0, 3.2 * len(keys)))
    for i, key in enumerate(keys):
        scoped = [r for r in rows if r["scenario"] == key]
        for label in sorted({r["strategy"] for r in scoped}, key=_strategy_order):
            line = sorted(
                (r for r in scoped if r["strategy"] == label), key=lambda r: r["distance"]
            )
            xs = [r["distance"] for r in line]
            colour = _COLOURS.get(label, "grey")
            for ax, metric in zip(axes[i], ("rmse", "d_max"), strict=True):
                ys = [np.nan if r[metric] is None else max(_FLOOR_M, r[metric]) for r in line]
                ax.plot(xs, ys, "o-", color=colour, label=label)
                for x, r in zip(xs, line, strict=True):
                    if r[metric] is None:
                        ax.plot(x, 1.0, "X", color=colour, markersize=9)
        for ax, metric in zip(axes[i], ("RMSE$_{xy}$ (m)", "$d_{max}$ (m)"), strict=True):
            ax.set_xlabel("modules from the active module M0")
            ax.set_ylabel(metric)
            ax.set_yscale("log")
            ax.set_ylim(_FLOOR_M, 2.0)
            ax.set_xticks([1, 2, 3])
            ax.set_title(key.replace("_", " "), fontsize=9)
            ax.legend(fontsize=7, frameon=False)
    fig.suptitle("Interference against distance on 1x4 (X: off the platform)", fontsize=10)
    return save_figure(fig, path, dpi=130)


def _grid3_figure(beyond: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    rows = [b for b in beyond if b["scenario"].startswith("3x3")]
    if not rows:
        return None

    from mantagrid.plotting import figure_grid, save_figure

    keys = [k for k in SCENARIOS if any(r["scenario"] == k for r in rows)]
    labels = sorted({r["strategy"] for r in rows}, key=_strategy_order)
    fig, axes = figure_grid(1, 1, (8.0, 3.2))
    ax = axes[0][0]
    width = 0.8 / len(labels)
    for k, label in enumerate(labels):
        for i, key in enumerate(keys):
            row = next((r for r in rows if r["scenario"] == key and r["strategy"] == label), None)
            value = row["rmse"] if row and row["rmse"] is not None else _FLOOR_M
            ax.bar(
                i + (k - (len(labels) - 1) / 2) * width,
                value,
                width,
                color=_COLOURS.get(label, "grey"),
                label=label if i == 0 else None,
            )
    ax.set_xticks(
        range(len(keys)),
        [
            k.replace("3x3_from_", "active ").replace("3x3_", "active ").replace("_", "\n", 1)
            for k in keys
        ],
        fontsize=7,
    )
    ax.set_yscale("log")
    ax.set_ylabel("RMSE$_{xy}$ of the sphere on M4 (m)")
    ax.set_title("3x3: passive sphere on the centre module", fontsize=10)
    ax.legend(fontsize=7, frameon=False)
    return save_figure(fig, path, dpi=130)


# ------------------------------------------------------------------------------ run
def run(options: ExperimentOptions) -> ExperimentReport:
    out_dir = options.out_dir
    rows = run_trials(
        trials(options),
        run_trial,
        out_dir,
        jobs=options.jobs,
        show_progress=options.show_progress,
        description=NAME,
    )
    command = command_line(NAME, options)
    paper_rows = [r for r in rows if r["grid"] == "2x2"]
    summary = summarise(paper_rows) if paper_rows else []
    files: list[Path] = []
    text: list[str] = []
    notes = (
        "Displacement of the passive object from its start, metres, mean over repeats "
        "(RMSE_xy = sqrt(mean d^2) over the manipulation, d_max, d_fin at its end); "
        "lost = left its module in k of n repeats; delta = % RMSE reduction against none "
        "(— where none stays under 0.1 mm). "
        "paper_*: Table II (hardware). comp: the paper's strategy, applied to the passive "
        "object's module; level: ours, on every neighbour of the active module."
    )
    if summary:
        t2 = table_two(summary)
        md, csv_path, table = write_table(
            out_dir,
            "table2",
            TABLE_TWO_COLUMNS,
            display(t2),
            title="Interference on a neighbouring module's object (Table II layout)",
            notes=notes,
            command=command,
        )
        md2, csv2, _ = write_table(
            out_dir,
            "strategies",
            SUMMARY_COLUMNS,
            display(summary),
            title="Interference: every scenario, object and strategy",
            notes=notes,
            command=command,
        )
        files += [md, csv_path, md2, csv2]
        text.append(table)
        for name, keys, title in (
            ("target", ("target_adjacent", "target_diagonal"), "Target reaching"),
            (
                "target-far",
                ("target_adjacent_far", "target_diagonal_far"),
                "Target reaching, far tour (waypoints 0.18 m from the centre)",
            ),
            ("passing", ("passing_perpendicular", "passing_opposite"), "Object passing"),
            (
                "passing-strong",
                ("passing_perpendicular_h0.10", "passing_opposite_h0.15"),
                "Object passing, larger slopes (h_raise 0.10 m perpendicular, 0.15 m opposite)",
            ),
        ):
            figure = _bars(paper_rows, summary, keys, out_dir / f"influence-{name}.png", title)
            if figure is not None:
                files.append(figure)
    beyond = beyond_summary([r for r in rows if r["grid"] != "2x2"])
    if beyond:
        md3, csv3, table3 = write_table(
            out_dir,
            "beyond",
            SUMMARY_COLUMNS,
            display(beyond),
            title="Interference beyond 2x2: 3x3 centre module, attenuation on 1x4",
            notes="distance: modules (Chebyshev) between the passive object's module and the "
            "nearest active one.",
            command=command,
        )
        files += [md3, csv3]
        text.append(table3)
        for figure in (
            _grid3_figure(beyond, out_dir / "grid3x3.png"),
            _attenuation_figure(beyond, out_dir / "attenuation.png"),
        ):
            if figure is not None:
                files.append(figure)
    return ExperimentReport(NAME, "\n\n".join(text), files, comparison(summary))

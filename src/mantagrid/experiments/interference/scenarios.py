"""The interference scenarios, strategies and constants (see the package docstring)."""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from mantagrid.control.compensation import Compensation, get_strategy
from mantagrid.control.passing import PassingSchedule, timed_schedule_for
from mantagrid.layout import Layout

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
        return (
            base
            if self.h_raise_m is None
            else base.model_copy(update={"h_raise_m": self.h_raise_m})
        )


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


def _paper_scenarios() -> list[Scenario]:
    """The 2x2 scenarios: the paper's four, their far and strong variants, the still ones."""
    tour_m0 = ActiveTask("tour", 0, waypoints=TARGET_TOUR)
    far_m0 = ActiveTask("tour", 0, waypoints=_tour(FAR_TOUR_OFFSET_M))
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
    return out


def _beyond_scenarios() -> list[Scenario]:
    """3x3 (the centre module M4) and attenuation with distance (1x4)."""
    three = Layout(3, 3)
    out: list[Scenario] = []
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
    return out


def _scenarios() -> dict[str, Scenario]:
    return {s.key: s for s in (*_paper_scenarios(), *_beyond_scenarios())}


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


def definition(scenario: Scenario, choice: StrategyChoice) -> str:
    """A fingerprint of a trial's scenario and strategy (and the constants every trial uses),
    so that rows stored before a scenario changed are not reused."""
    text = repr((scenario, choice, PLACEMENT_JITTER_M, RAMP_S, ACTIVE_OBJECT, SETTLE_S, STILL_S))
    return hashlib.sha1(text.encode()).hexdigest()[:12]

"""What shapes a reach task: the task, its config (grouped), its result and outcomes."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from pydantic import Field

from mantagrid.configuration import ConfigModel
from mantagrid.control.passing import (
    PassDirection,
    PassingSchedule,
    RetryPolicy,
    timed_schedule_for,
)
from mantagrid.control.position import PositionGains
from mantagrid.control.position import gains_for as default_gains_for
from mantagrid.objects import ObjectSpec, kindred_name

PassMode = Literal["timed", "closed-loop"]
PASS_MODES: tuple[PassMode, ...] = ("timed", "closed-loop")

Outcome = Literal[
    "reached",
    "lost",
    "stale_tracking",
    "timeout",
    "retries_exhausted",
    "replans_exhausted",
    "actuator_dead",
    "plan_failed",
    "displaced",
    "target_blocked",
    "parked",
]

LOST_EVENTS = frozenset({"object_off_platform", "object_below_fabric"})
"""Platform events that mean the object has left the sheet."""


class SuccessCriteria(ConfigModel):
    """When a task has reached its target."""

    threshold_m: float = Field(0.03, gt=0.0, le=1.0, description="success radius")
    settle_speed_mps: float = Field(0.05, gt=0.0, description="and slower than this")
    settle_time_s: float = Field(1.0, gt=0.0, description="for this long")


class RefineConfig(ConfigModel):
    """After an object has settled within the success radius, keep positioning it towards a
    tighter aim for a bounded time: the success radius decides success, this the final
    error. The task ends as soon as the object is slower than ``settle_speed_mps`` within
    ``aim_m`` for ``settle_time_s``, once ``max_time_s`` have passed (never past the
    task's timeout: a settled object is never turned into a timeout), or once the object is,
    or at its velocity will be by the next step, ``slack_m`` further from its target than
    it settled or outside the success radius. An object that nevertheless ends outside the
    radius must settle again (``runtime.settling``)."""

    aim_m: float | None = Field(
        None, gt=0.0, le=1.0, description="the tighter radius; None: end at success"
    )
    max_time_s: float = Field(5.0, ge=0.0, description="at most this long after success")
    slack_m: float = Field(
        0.005,
        ge=0.0,
        description="refining stops once the object is (or by the next step would be) this "
        "much further from the target than it settled, or outside the success radius",
    )


class CentringConfig(ConfigModel):
    """Position control to the module centre before each pass, so that every pass starts
    where the schedules were measured."""

    enabled: bool = True
    tolerance_m: float = Field(0.04, gt=0.0)
    timeout_s: float = Field(6.0, gt=0.0)


class ClosedLoopConfig(ConfigModel):
    """Our closed-loop transfer: a speed-regulated slope until the object is past the
    boundary, then braking and position control in the destination."""

    h_raise_m: float = Field(0.12, gt=0.0, le=1.0, description="slope of the first attempt")
    window_s: float = Field(4.0, gt=0.0, description="how long a slope waits for the crossing")
    window_max_factor: float = Field(
        3.0,
        ge=1.0,
        description="the window grows up to this factor while the object still moves towards "
        "the boundary by at least progress_min_m per second",
    )
    progress_min_m: float = Field(0.01, ge=0.0)
    ramp_time_s: float = Field(2.0, gt=0.0, description="level to h_raise in this time")
    pass_speed_mps: float = Field(0.15, gt=0.0, description="the speed across the boundary")
    far_side_fraction: float = Field(
        0.5,
        ge=0.0,
        le=2.0,
        description="the destination's own actuators go to -fraction x h (the timed rule is 1: "
        "the slope continues; 0 makes a valley at the boundary that long objects cannot leave)",
    )
    far_side_max_fraction: float = Field(
        1.0,
        ge=0.0,
        le=2.0,
        description="an object stalled near the boundary deepens the destination side (by "
        "0.05 x h per step) up to this fraction, so it slides out of the boundary's valley",
    )
    handover_margin_m: float = Field(0.03, ge=0.0, description="past the boundary: hand over")
    catch_time_s: float = Field(3.0, gt=0.0)
    brake_gain: float = Field(1.5, ge=0.0, description="tilt (rad) per m/s while braking")
    brake_until_mps: float = Field(0.05, ge=0.0)
    handover_blend_s: float = Field(
        0.0,
        ge=0.0,
        le=5.0,
        description="a bumpless hand-over: over this time the pass's last heights blend "
        "into the brake's (the source's own actuators into level), so that the boundary "
        "under the object does not jump; 0: the brake's at once",
    )


class LaneConfig(ConfigModel):
    """Closed loop: lane keeping during a pass (tilt about the travel axis)."""

    offset_m: float = Field(0.12, ge=0.0, description="lateral lane of left/right passing")
    kp: float = Field(0.4, ge=0.0, description="metres of cross-tilt per metre of error")
    kd: float = Field(0.3, ge=0.0)
    max_m: float = Field(0.06, ge=0.0)


class ReachConfig(ConfigModel):
    """Everything that shapes how a reach task is executed."""

    mode: PassMode = "closed-loop"
    direction: PassDirection = "center"
    timeout_s: float = Field(90.0, gt=0.0)
    timeout_counts_waiting: bool = Field(
        True,
        description="multi-object runs: an object's waits for the others (the plan's step "
        "barrier, a pass that shares its actuators; it holds its module meanwhile) count "
        "towards its timeout_s; False: only its own passing and positioning do",
    )
    success: SuccessCriteria = SuccessCriteria()
    refine: RefineConfig = RefineConfig()
    centring: CentringConfig = CentringConfig()
    schedule: PassingSchedule | None = Field(
        None, description="timed schedule of the first attempt (default: the object's)"
    )
    retry: RetryPolicy = RetryPolicy()
    gains: PositionGains | None = Field(None, description="default: the object class's")
    schedules: dict[str, PassingSchedule] = Field(
        default_factory=dict,
        description="timed schedules by object name, over control.passing.TIMED_SCHEDULES "
        "(a sheet's tuning, runtime.tuning); ``schedule`` still wins",
    )
    object_gains: dict[str, PositionGains] = Field(
        default_factory=dict,
        description="position gains by object name, over control.position.DEFAULT_GAINS "
        "(a sheet's tuning); ``gains`` still wins",
    )
    closed_loop: ClosedLoopConfig = ClosedLoopConfig()
    lane: LaneConfig = LaneConfig()
    stale_wait_s: float = Field(2.0, gt=0.0, description="no valid pose this long: give up")
    max_replans: int = Field(3, ge=0, le=20)

    def gains_for(self, obj: ObjectSpec | str) -> PositionGains:
        """The position gains an object gets: ``gains``, its ``object_gains`` (by its name,
        then, for an object not in the table such as a custom box, by the catalogue object
        of its kind: ``objects.kindred_name``), the code's default for its name."""
        if self.gains is not None:
            return self.gains
        names = _lookup_names(obj)
        for name in names:
            if name in self.object_gains:
                return self.object_gains[name]
        return default_gains_for(names[0])

    def schedule_for(self, obj: ObjectSpec | str) -> PassingSchedule:
        """The first timed schedule an object gets: ``schedule``, ``schedules`` (by name,
        then by kind, as :meth:`gains_for`), the code's default for its name."""
        if self.schedule is not None:
            return self.schedule
        names = _lookup_names(obj)
        for name in names:
            if name in self.schedules:
                return self.schedules[name]
        return timed_schedule_for(names[0])

    @property
    def threshold_m(self) -> float:
        """The success radius (``success.threshold_m``)."""
        return self.success.threshold_m


def _lookup_names(obj: ObjectSpec | str) -> tuple[str, ...]:
    """The names an object's per-object settings are looked up by: its own, then its kind's."""
    if isinstance(obj, str):
        return (obj,)
    kin = kindred_name(obj)
    return (obj.name,) if kin == obj.name else (obj.name, kin)


@dataclass(frozen=True)
class ReachTask:
    """Move ``obj`` from ``start`` to ``target`` (platform frame, metres)."""

    obj: ObjectSpec
    start: tuple[float, float]
    target: tuple[float, float]


@dataclass
class ReachResult:
    """How a reach task ended (the ``mantagrid reach --json`` object, plus details)."""

    object_name: str
    success: bool
    outcome: Outcome
    final_error_m: float | None
    final_position: tuple[float, float] | None
    time_s: float
    modules_visited: list[int]
    transfers: int
    retries: int
    replans: int
    start: tuple[float, float]
    target: tuple[float, float]
    reason: str = ""
    """Why it failed, in words (the ``failed`` event's message); empty on success."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "object": self.object_name,
            "success": self.success,
            "final_error_m": self.final_error_m,
            "time_s": self.time_s,
            "modules_visited": list(self.modules_visited),
            "transfers": self.transfers,
            "retries": self.retries,
            "outcome": self.outcome,
            "replans": self.replans,
            "start": list(self.start),
            "target": list(self.target),
            "final_position": None if self.final_position is None else list(self.final_position),
            "reason": self.reason,
        }

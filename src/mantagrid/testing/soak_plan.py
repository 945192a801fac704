"""The plan of a soak: which reach tasks, which fault in which task, what each must give.

:func:`plan_soak` draws ``tasks`` short reach tasks on the emulated 2x2 rig (:mod:`.rig`)
from a seed: most are reaches inside one module (4-6 cm from a start near its centre, a
few seconds), some a timed pass to an edge neighbour. A task gets a fault with probability
``fault_rate``; the kinds come in shuffled rounds of all seven (:data:`FAULT_KINDS`), so
every kind appears once per seven faults. :func:`documented_outcomes` is the outcome each
fault must give, from the fault table of ``docs/hardware/platform.md``
(``HardwarePlatform``'s ``_FAULT_KINDS``) and the reach outcomes.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Literal, get_args

import numpy as np

from mantagrid.runtime.reach_config import Outcome
from mantagrid.testing.rig import LAYOUT

FaultKind = Literal[
    "unplug",
    "stall",
    "lost_encoder",
    "frames",
    "mocap_dropout",
    "rigid_body_lost",
    "sigterm",
]
FAULT_KINDS: tuple[FaultKind, ...] = get_args(FaultKind)
TaskKind = Literal["module", "neighbour"]

REACH_OUTCOMES: frozenset[str] = frozenset(get_args(Outcome))
"""What a task that ran to its end gives (``ReachResult.outcome``)."""
PLATFORM_OUTCOMES: dict[FaultKind, str] = {
    "unplug": "board_disconnected",
    "stall": "actuator_stalled",
    "lost_encoder": "encoder_fault",
    "sigterm": "interrupted",
}
"""Faults that stop the task: the platform's fault kind (``_FAULT_KINDS``) is the outcome."""

STALE_WAIT_S = 1.0
"""``ReachConfig.stale_wait_s`` of every soak task."""
STALENESS_LIMIT_S = 0.2
"""``mocap.staleness_limit_s`` of the rig."""
TIMING_MARGIN_S = 0.3
"""Invalid tracking within this of ``stale_wait_s`` may end either way (wall-clock jitter)."""
MODULE_TIMEOUT_S = 3.0
NEIGHBOUR_TIMEOUT_S = 7.0
STALL_ABOVE_M = 0.003
"""A stalled board loses its upward steps this far above rest."""


@dataclass(frozen=True)
class Fault:
    """One injected fault (what each field means depends on ``kind``)."""

    kind: FaultKind
    board: str | None = None
    """unplug, stall, lost_encoder, frames: the board (A0-A8)."""
    step: int = 0
    """unplug, frames, mocap_dropout, rigid_body_lost: injected after this control period."""
    duration_s: float = 0.0
    """mocap_dropout, rigid_body_lost: for this long (wall clock)."""
    delay_s: float = 0.0
    """sigterm: after the task started; lost_encoder: after the faulty board started."""


@dataclass(frozen=True)
class TaskPlan:
    """One reach task of the soak."""

    index: int
    kind: TaskKind
    module: int
    start: tuple[float, float]
    target: tuple[float, float]
    timeout_s: float
    fault: Fault | None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TaskPlan:
        fault = data.get("fault")
        return cls(
            index=int(data["index"]),
            kind=data["kind"],
            module=int(data["module"]),
            start=(float(data["start"][0]), float(data["start"][1])),
            target=(float(data["target"][0]), float(data["target"][1])),
            timeout_s=float(data["timeout_s"]),
            fault=None if fault is None else Fault(**fault),
        )


def _rounded(xy: tuple[float, float] | np.ndarray) -> tuple[float, float]:
    return (round(float(xy[0]), 4), round(float(xy[1]), 4))


def rising_corner(module: int, start: tuple[float, float], target: tuple[float, float]) -> int:
    """The module's corner actuator furthest against the direction of travel (it rises)."""
    dx, dy = target[0] - start[0], target[1] - start[1]
    cx, cy = LAYOUT.module_center(module)

    def along(actuator: int) -> float:
        x, y = LAYOUT.actuator_xy(actuator)
        return (x - cx) * dx + (y - cy) * dy

    return min(LAYOUT.actuators_of(module), key=along)


def plan_soak(tasks: int, seed: int = 0, fault_rate: float = 0.3) -> list[TaskPlan]:
    """``tasks`` reach tasks with faults drawn from ``seed`` (see the module docstring)."""
    rng = np.random.default_rng(seed)
    kinds: list[FaultKind] = []
    plans: list[TaskPlan] = []
    for index in range(tasks):
        module = int(rng.integers(LAYOUT.n_modules))
        centre = np.array(LAYOUT.module_center(module))
        start = _rounded(centre + rng.uniform(-0.02, 0.02, 2))
        if rng.random() < 0.15:
            neighbour = int(rng.choice(LAYOUT.edge_neighbours(module)))
            towards = np.array(LAYOUT.module_center(neighbour)) - centre
            kind: TaskKind = "neighbour"
            target = _rounded(centre + towards * 0.8)  # 10 cm short of its centre (0.5 m pitch)
            timeout_s = NEIGHBOUR_TIMEOUT_S
        else:
            angle = rng.uniform(0.0, 2.0 * math.pi)
            radius = rng.uniform(0.04, 0.06)  # beyond the 3 cm success radius
            kind = "module"
            target = _rounded(
                np.array(start) + radius * np.array([math.cos(angle), math.sin(angle)])
            )
            timeout_s = MODULE_TIMEOUT_S
        fault: Fault | None = None
        if rng.random() < fault_rate:
            if not kinds:
                kinds = [FAULT_KINDS[i] for i in rng.permutation(len(FAULT_KINDS))]
            fault = _fault(kinds.pop(), rng, module, start, target)
        plans.append(TaskPlan(index, kind, module, start, target, timeout_s, fault))
    return plans


def _fault(
    kind: FaultKind,
    rng: np.random.Generator,
    module: int,
    start: tuple[float, float],
    target: tuple[float, float],
) -> Fault:
    step = int(rng.integers(1, 5))  # early: every task runs at least this long
    corners = LAYOUT.actuators_of(module)
    if kind in ("unplug", "frames"):
        return Fault(kind, board=f"A{int(rng.integers(LAYOUT.n_actuators))}", step=step)
    if kind == "stall":
        return Fault(kind, board=f"A{rising_corner(module, start, target)}")
    if kind == "lost_encoder":
        board = f"A{int(rng.choice(corners))}"
        return Fault(kind, board=board, delay_s=round(float(rng.uniform(0.3, 1.3)), 2))
    if kind == "mocap_dropout":
        return Fault(kind, step=step, duration_s=round(float(rng.uniform(0.1, 2.0)), 2))
    if kind == "rigid_body_lost":
        return Fault(kind, step=step, duration_s=round(float(rng.uniform(0.1, 2.5)), 2))
    return Fault(kind, delay_s=round(float(rng.uniform(0.2, 1.0)), 2))


def invalid_s(fault: Fault) -> float:
    """About how long the object's pose is invalid during a tracking fault."""
    if fault.kind == "mocap_dropout":
        return fault.duration_s - STALENESS_LIMIT_S  # poses go stale after the limit
    return fault.duration_s


def documented_outcomes(fault: Fault | None) -> frozenset[str]:
    """The outcomes a task with ``fault`` may end with (see the module docstring).

    A fault the driver or the executor absorbs (damaged frames, a short dropout or
    occlusion) leaves the task to end as a reach ends; a tracking fault longer than
    ``stale_wait_s`` ends it as ``stale_tracking``; the others stop it with the platform's
    fault kind.
    """
    if fault is None or fault.kind == "frames":
        return REACH_OUTCOMES
    if fault.kind in PLATFORM_OUTCOMES:
        return frozenset({PLATFORM_OUTCOMES[fault.kind]})
    gone = invalid_s(fault)
    if gone >= STALE_WAIT_S + TIMING_MARGIN_S:
        return frozenset({"stale_tracking"})
    if gone <= STALE_WAIT_S - TIMING_MARGIN_S:
        return REACH_OUTCOMES - {"stale_tracking"}
    return REACH_OUTCOMES


def documented_events(fault: Fault | None) -> frozenset[str]:
    """Platform events the task's log must hold when ``fault`` was injected."""
    if fault is None or fault.kind == "sigterm":
        return frozenset()
    if fault.kind == "frames":
        return frozenset({"frame_error"})
    if fault.kind == "rigid_body_lost":
        return frozenset({"rigid_body_lost"})
    if fault.kind == "mocap_dropout":
        if invalid_s(fault) >= TIMING_MARGIN_S:
            return frozenset({"mocap_stale"})
        return frozenset()
    return frozenset({PLATFORM_OUTCOMES[fault.kind], "safe_stop"})

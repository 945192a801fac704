"""The shared-actuator arbiter: one writer per actuator per control step (pure).

When several objects are handled in parallel, neighbouring modules share actuators (two on a
common edge, one at a common corner), so two controllers may ask for different heights of
one actuator in the same step. :func:`arbitrate` takes every controller's requests and
returns one height per actuator, with exactly one writer each, plus a record of every
contested actuator for the run log.

Rule, for each actuator requested by more than one writer:

1. **Role priority**: ``passing`` > ``positioning`` > ``compensation`` > ``hold`` (an object
   crossing an edge needs its actuators most; holding a resting object level least).
2. **Ties** (equal role) are broken deterministically by ``tie_break``: ``"first"``
   (default) keeps the request that comes first in the given list, ``"module"`` the one of
   the lower module id (then the first in the list).
3. With ``mode="blend"``, equal-role requests at the top priority are instead averaged
   (arithmetic mean, no weights); the record names the tie-break winner as the writer and
   the others as blended.

Lower-priority requests for a contested actuator are dropped (never mixed in), so no two
writers ever reach one actuator in one step. A writer may make several requests (one per
module it drives); they compete like any others, and a record lists each writer once.
Uncontested actuators get their single request unchanged and no record.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal, cast

from mantagrid.errors import ControlError
from mantagrid.layout import Layout

Role = Literal["passing", "positioning", "compensation", "hold"]
ROLES: tuple[Role, ...] = ("passing", "positioning", "compensation", "hold")
"""Roles from the highest priority to the lowest."""

ArbiterMode = Literal["priority", "blend"]
TieBreak = Literal["first", "module"]


@dataclass(frozen=True)
class ActuatorRequest:
    """What one writer (a program, a controller, a compensation) wants for some actuators in
    one control step: the heights (metres from rest), the priority class ``role``, the
    module it acts on, and what the writer is doing (``phase``: ``centre``, ``pass``,
    ``catch``, ``settle``, ``position``, ``hold``, ...), for logs and progress."""

    writer: str
    role: Role
    module: int
    heights: Mapping[int, float]
    phase: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.writer, str) or not self.writer:
            raise ControlError(
                f"arbiter request: writer must be a non-empty str, got {self.writer!r}"
            )
        if self.role not in ROLES:
            raise ControlError(
                f"arbiter request from {self.writer!r}: unknown role {self.role!r}; "
                f"roles are {', '.join(ROLES)}"
            )
        if isinstance(self.module, bool) or not isinstance(self.module, int):
            raise ControlError(f"arbiter request from {self.writer!r}: module must be an int")
        for actuator, height in self.heights.items():
            if isinstance(actuator, bool) or not isinstance(actuator, int) or actuator < 0:
                raise ControlError(
                    f"arbiter request from {self.writer!r}: bad actuator id {actuator!r}"
                )
            if not isinstance(height, (int, float)) or not math.isfinite(height):
                raise ControlError(
                    f"arbiter request from {self.writer!r}: height {height!r} for actuator "
                    f"A{actuator} is not a finite number"
                )

    @property
    def rank(self) -> int:
        """0 for the highest-priority role."""
        return ROLES.index(self.role)


RequestLike = ActuatorRequest | tuple[str, str, int, Mapping[int, float]]


@dataclass(frozen=True)
class ArbitrationRecord:
    """How one contested actuator was decided (for logging)."""

    actuator: int
    winner: str
    losers: tuple[str, ...]
    """The other writers whose requests were dropped (each once, in request order; a writer
    that won with one request and also made another is not a loser)."""
    requested: tuple[tuple[str, str, float], ...]
    """Every request for this actuator as (writer, role, height), in request order."""
    rule: str
    """``priority`` (one request had the highest role), ``tie:first`` / ``tie:module`` (equal
    roles, broken by request order / module id) or ``blend`` (equal roles averaged)."""
    height: float
    blended: tuple[str, ...] = ()
    """With ``blend``: the other writers averaged in with ``winner`` (each once)."""

    def to_dict(self) -> dict[str, object]:
        return {
            "actuator": self.actuator,
            "winner": self.winner,
            "losers": list(self.losers),
            "blended": list(self.blended),
            "requested": [{"writer": w, "role": r, "height": h} for w, r, h in self.requested],
            "rule": self.rule,
            "height": self.height,
        }


@dataclass(frozen=True)
class Arbitration:
    """The arbiter's answer: one height and one writer per requested actuator."""

    heights: dict[int, float]
    writers: dict[int, str]
    records: tuple[ArbitrationRecord, ...] = field(default=())


def _as_request(item: RequestLike) -> ActuatorRequest:
    if isinstance(item, ActuatorRequest):
        return item
    if not isinstance(item, tuple) or len(item) != 4:
        raise ControlError(
            f"arbiter request {item!r}: expected (writer, role, module, {{actuator: height}})"
        )
    writer, role, module, heights = item
    if not isinstance(heights, Mapping):
        raise ControlError(f"arbiter request from {writer!r}: heights must be a mapping")
    return ActuatorRequest(writer, cast(Role, role), module, dict(heights))


def _distinct(names: Iterable[str]) -> tuple[str, ...]:
    """Names in first-seen order, each once."""
    return tuple(dict.fromkeys(names))


def arbitrate(
    requests: Sequence[RequestLike],
    *,
    mode: ArbiterMode = "priority",
    tie_break: TieBreak = "first",
    layout: Layout | None = None,
) -> Arbitration:
    """Merge ``requests`` into one command per actuator (see the module docstring).

    With ``layout``, every requested actuator must belong to the request's module
    (:class:`~mantagrid.errors.ControlError` otherwise). Results are sorted by actuator id.
    """
    if mode not in ("priority", "blend"):
        raise ControlError(f"arbiter mode {mode!r}: choose priority or blend")
    if tie_break not in ("first", "module"):
        raise ControlError(f"arbiter tie_break {tie_break!r}: choose first or module")
    items = [_as_request(r) for r in requests]
    if layout is not None:
        for req in items:
            own = set(layout.actuators_of(req.module))
            stray = sorted(a for a in req.heights if a not in own)
            if stray:
                raise ControlError(
                    f"arbiter request from {req.writer!r}: actuators "
                    f"{', '.join(f'A{a}' for a in stray)} are not corners of M{req.module}"
                )
    by_actuator: dict[int, list[tuple[int, ActuatorRequest, float]]] = {}
    for index, req in enumerate(items):
        for actuator, height in req.heights.items():
            by_actuator.setdefault(actuator, []).append((index, req, float(height)))

    heights: dict[int, float] = {}
    writers: dict[int, str] = {}
    records: list[ArbitrationRecord] = []
    for actuator in sorted(by_actuator):
        entries = by_actuator[actuator]
        if len(entries) == 1:
            _, req, height = entries[0]
            heights[actuator], writers[actuator] = height, req.writer
            continue
        top = min(req.rank for _, req, _ in entries)
        best = [e for e in entries if e[1].rank == top]
        if tie_break == "module":
            best.sort(key=lambda e: (e[1].module, e[0]))
        winner = best[0]
        blended: tuple[str, ...] = ()
        if len(best) == 1:
            rule, height = "priority", winner[2]
        elif mode == "blend":
            rule = "blend"
            height = sum(e[2] for e in best) / len(best)
            blended = _distinct(e[1].writer for e in best if e[1].writer != winner[1].writer)
        else:
            rule, height = f"tie:{tie_break}", winner[2]
        kept = {winner[1].writer, *blended}
        heights[actuator], writers[actuator] = height, winner[1].writer
        records.append(
            ArbitrationRecord(
                actuator=actuator,
                winner=winner[1].writer,
                losers=_distinct(req.writer for _, req, _ in entries if req.writer not in kept),
                requested=tuple((req.writer, req.role, h) for _, req, h in entries),
                rule=rule,
                height=height,
                blended=blended,
            )
        )
    return Arbitration(heights=heights, writers=writers, records=tuple(records))

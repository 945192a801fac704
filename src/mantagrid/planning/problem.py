"""Planning requests: the objects to move, the separation policy, and the checks on both.

Time is discrete: at every step ``t = 0, 1, ...`` each object occupies one module, and
between two steps it either waits or moves to an edge-adjacent module (4-connected).

**Active and passive.** An object is *active* at step ``t`` when it is not parked and is
not sitting in its target module at that step; otherwise it is *passive*. A parked object is
passive for all time. The definition looks at the current step only, so an object that has
arrived is passive, and one that is displaced from its target again (the fallback search may
do that) is active while it is away.

**Rules that hold under every policy** (for every pair of distinct objects ``i``, ``j``):

* *vertex*: never two objects in one module at one step (parked objects included);
* *no swap*: never ``i: a -> b`` and ``j: b -> a`` in the same step;
* *follow*: unless :attr:`SeparationPolicy.follow` is set, an object may not move into a
  module that another object occupies at the start of that step, even if that object
  leaves it in the same step (with ``follow`` on, chains of such moves and rotations of
  four objects round a 2x2 block are allowed; swaps never are).

**Separation policies** add, at every step, a rule on the modules of two objects ``i`` and
``j`` whose separation *applies* (see below):

* ``same-module`` (the paper): nothing more;
* ``edge-adjacent``: they are not edge-adjacent (edge neighbours share two actuators);
* ``diagonal``: they are neither edge- nor diagonal neighbours (no shared actuator at all).

By default the separation applies only when *both* objects are active: the paper's concern
is two objects that both need their modules' actuators for passing. A passive object (at its
target, or parked) still blocks its own module but an active object may pass beside it.
With :attr:`SeparationPolicy.separate_passive` the separation applies when *either* object is
active, so a moving object never comes next to a resting one (safer for objects that a
tilting shared actuator would disturb, and harder to plan). Two passive objects are never
separated, so targets may be neighbours under every policy: only equal targets are refused.
"""

from __future__ import annotations

import numbers
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, cast

from mantagrid.dead_actuators import DeadActuators, actuator_names
from mantagrid.errors import PlanRequestError, RouteBlockedError
from mantagrid.layout import Layout

PolicyKind = Literal["same-module", "edge-adjacent", "diagonal"]
POLICY_KINDS: tuple[PolicyKind, ...] = ("same-module", "edge-adjacent", "diagonal")

_ZONE_OFFSETS: dict[str, tuple[tuple[int, int], ...]] = {
    "same-module": (),
    "edge-adjacent": ((-1, 0), (0, -1), (0, 1), (1, 0)),
    "diagonal": ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)),
}

_MAX_LISTED = 6


@dataclass(frozen=True)
class SeparationPolicy:
    """How far apart objects must stay (see the module docstring for the exact rules).

    ``kind`` is ``same-module``, ``edge-adjacent`` or ``diagonal``. ``follow`` (default
    False, the safe choice) allows moving into a module in the step its occupant leaves it.
    ``separate_passive`` (default False) applies the separation also between an active and a
    passive object, not only between two active ones.
    """

    kind: PolicyKind = "same-module"
    follow: bool = False
    separate_passive: bool = False

    def __post_init__(self) -> None:
        if self.kind not in POLICY_KINDS:
            raise PlanRequestError(
                f"unknown separation policy {self.kind!r}: choose one of {', '.join(POLICY_KINDS)}"
            )
        if not isinstance(self.follow, bool) or not isinstance(self.separate_passive, bool):
            raise PlanRequestError("policy options follow and separate_passive must be booleans")

    @classmethod
    def parse(cls, value: SeparationPolicy | str) -> SeparationPolicy:
        """A policy from itself or from its kind's name (``"edge-adjacent"``)."""
        if isinstance(value, SeparationPolicy):
            return value
        if not isinstance(value, str) or value.strip().lower() not in POLICY_KINDS:
            raise PlanRequestError(
                f"unknown separation policy {value!r}: choose one of {', '.join(POLICY_KINDS)}"
            )
        return cls(cast(PolicyKind, value.strip().lower()))

    @property
    def zone_offsets(self) -> tuple[tuple[int, int], ...]:
        """(drow, dcol) offsets of the modules another object may not occupy (may be empty)."""
        return _ZONE_OFFSETS[self.kind]

    def applies(self, active_a: bool, active_b: bool) -> bool:
        """Whether the separation rule binds two objects with these activity flags."""
        if self.separate_passive:
            return active_a or active_b
        return active_a and active_b

    def describe(self) -> str:
        """One line for people, e.g. ``edge-adjacent (follow off, passive objects exempt)``."""
        follow = "follow on" if self.follow else "follow off"
        passive = "passive objects separated" if self.separate_passive else "passive exempt"
        return f"{self.kind} ({follow}, {passive})"


@dataclass(frozen=True)
class PlanTask:
    """One object of a request: its name, start module and target module.

    A parked object does not move: its target must equal its start, and it blocks that
    module for all time (see :meth:`parked_at`).
    """

    name: str
    start: int
    target: int
    parked: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise PlanRequestError(f"object name {self.name!r}: expected a non-empty string")
        for what, value in (("start", self.start), ("target", self.target)):
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise PlanRequestError(
                    f"object {self.name!r}: {what} must be a module id (int), got {value!r}"
                )
            object.__setattr__(self, what, int(value))  # numpy integers become plain ints
        if not isinstance(self.parked, bool):
            raise PlanRequestError(f"object {self.name!r}: parked must be a boolean")
        if self.parked and self.target != self.start:
            raise PlanRequestError(
                f"parked object {self.name!r} starts in M{self.start} but targets "
                f"M{self.target}: a parked object does not move (give target = start)"
            )

    @classmethod
    def parked_at(cls, name: str, module: int) -> PlanTask:
        """A parked object sitting in ``module``."""
        return cls(name, module, module, parked=True)


@dataclass(frozen=True)
class GridGraph:
    """Flat precomputed neighbour lists of a grid for one policy (all ints, no objects).

    ``moves[c]`` is ``(c, *edge neighbours of c)`` (wait first); ``zone[c]`` lists the modules
    another object may not occupy while the separation applies (empty for same-module);
    ``row[c]``/``col[c]`` are the coordinates.
    """

    rows: int
    cols: int
    moves: tuple[tuple[int, ...], ...]
    zone: tuple[tuple[int, ...], ...]
    row: tuple[int, ...]
    col: tuple[int, ...]

    @property
    def n(self) -> int:
        return self.rows * self.cols

    @classmethod
    def build(
        cls, rows: int, cols: int, policy: SeparationPolicy, dead: DeadActuators | None = None
    ) -> GridGraph:
        """The graph; with ``dead`` actuators, a move is left out when its pass would move
        one of them (:meth:`~mantagrid.dead_actuators.DeadActuators.can_pass`)."""
        moves: list[tuple[int, ...]] = []
        zone: list[tuple[int, ...]] = []
        for c in range(rows * cols):
            r, k = divmod(c, cols)
            step = [
                (r + dr) * cols + (k + dk)
                for dr, dk in ((-1, 0), (0, -1), (0, 1), (1, 0))
                if 0 <= r + dr < rows and 0 <= k + dk < cols
            ]
            if dead:
                step = [v for v in step if dead.can_pass(c, v)]
            moves.append((c, *step))
            zone.append(
                tuple(
                    (r + dr) * cols + (k + dk)
                    for dr, dk in policy.zone_offsets
                    if 0 <= r + dr < rows and 0 <= k + dk < cols
                )
            )
        return cls(
            rows,
            cols,
            tuple(moves),
            tuple(zone),
            tuple(c // cols for c in range(rows * cols)),
            tuple(c % cols for c in range(rows * cols)),
        )

    def manhattan(self, a: int, b: int) -> int:
        return abs(self.row[a] - self.row[b]) + abs(self.col[a] - self.col[b])


@dataclass(frozen=True)
class PlanProblem:
    """A checked request: what the search algorithms work on.

    ``moving`` and ``parked`` are indices into ``tasks`` (request order).
    """

    layout: Layout
    policy: SeparationPolicy
    tasks: tuple[PlanTask, ...]
    graph: GridGraph
    moving: tuple[int, ...]
    parked: tuple[int, ...]

    @property
    def parked_cells(self) -> frozenset[int]:
        return frozenset(self.tasks[i].start for i in self.parked)


def _names(names: Sequence[str]) -> str:
    shown = ", ".join(repr(n) for n in names[:_MAX_LISTED])
    more = len(names) - _MAX_LISTED
    return shown + (f" and {more} more" if more > 0 else "")


def _pairs(pairs: Sequence[str]) -> str:
    shown = "; ".join(pairs[:_MAX_LISTED])
    more = len(pairs) - _MAX_LISTED
    return shown + (f"; and {more} more" if more > 0 else "")


def build_problem(
    layout: Layout,
    tasks: Sequence[PlanTask],
    policy: SeparationPolicy | str = "same-module",
    dead: DeadActuators | None = None,
) -> PlanProblem:
    """Check a request and precompute its graph; :class:`PlanRequestError` if ill-posed.

    Refused, with the objects named: duplicate names; more objects than modules; a start or
    target outside the grid; two starts in one module; two targets in one module; a target
    in a parked object's module; two objects whose start modules already break the policy at
    step 0; an object that parked objects wall off from its target; an object that ``dead``
    actuators cut off from its target (:class:`~mantagrid.errors.RouteBlockedError`, the
    actuators named).
    """
    pol = SeparationPolicy.parse(policy)
    items = tuple(tasks)
    for task in items:
        if not isinstance(task, PlanTask):
            raise PlanRequestError(f"expected PlanTask entries, got {task!r}")
    seen: dict[str, int] = {}
    dupes: list[str] = []
    for task in items:
        if task.name in seen and task.name not in dupes:
            dupes.append(task.name)
        seen[task.name] = 1
    if dupes:
        raise PlanRequestError(f"object names must be unique: {_names(dupes)} given twice")
    n = layout.n_modules
    if len(items) > n:
        raise PlanRequestError(
            f"{len(items)} objects but the {layout.grid} grid has only {n} modules "
            "(at most one object per module)"
        )
    for task in items:
        for what, module in (("start", task.start), ("target", task.target)):
            if not 0 <= module < n:
                raise PlanRequestError(
                    f"object {task.name!r}: {what} module {module} is outside the "
                    f"{layout.grid} grid (modules M0..M{n - 1})"
                )
    _check_distinct(items, "start", "start in")
    parked_by_cell = {t.start: t.name for t in items if t.parked}
    on_parked = [
        f"{t.name!r} targets M{t.target}, where parked object {parked_by_cell[t.target]!r} sits"
        for t in items
        if not t.parked and t.target in parked_by_cell
    ]
    if on_parked:
        raise PlanRequestError("target in a parked module: " + _pairs(on_parked))
    _check_distinct(items, "target", "target")
    graph = GridGraph.build(layout.rows, layout.cols, pol, dead)
    _check_start_separation(items, graph, pol)
    problem = PlanProblem(
        layout=layout,
        policy=pol,
        tasks=items,
        graph=graph,
        moving=tuple(i for i, t in enumerate(items) if not t.parked),
        parked=tuple(i for i, t in enumerate(items) if t.parked),
    )
    _check_reachable(problem)
    if dead:
        _check_not_cut_off(problem, dead)
    return problem


def _check_not_cut_off(problem: PlanProblem, dead: DeadActuators) -> None:
    """Every moving object's target lies in its start's part of the graph the dead
    actuators leave (moves are symmetric: a pass and its reverse move the same actuators)."""
    graph = problem.graph
    for i in problem.moving:
        task = problem.tasks[i]
        seen = {task.start}
        queue = deque([task.start])
        while queue:
            for v in graph.moves[queue.popleft()]:
                if v not in seen:
                    seen.add(v)
                    queue.append(v)
        if task.target not in seen:
            raise RouteBlockedError(
                f"object {task.name!r} cannot reach its target M{task.target} from "
                f"M{task.start}: every route needs a pass that moves a dead actuator "
                f"({actuator_names(dead.ids)})"
            )


def _check_distinct(items: tuple[PlanTask, ...], attr: str, verb: str) -> None:
    by_cell: dict[int, list[str]] = {}
    for task in items:
        by_cell.setdefault(getattr(task, attr), []).append(task.name)
    clashes = [
        f"{_names(names)} all {verb} M{cell}"
        if len(names) > 2
        else f"{names[0]!r} and {names[1]!r} both {verb} M{cell}"
        for cell, names in sorted(by_cell.items())
        if len(names) > 1
    ]
    if clashes:
        raise PlanRequestError(f"two objects per module is never allowed: {_pairs(clashes)}")


def _check_start_separation(
    items: tuple[PlanTask, ...], graph: GridGraph, policy: SeparationPolicy
) -> None:
    by_cell = {t.start: i for i, t in enumerate(items)}
    clashes: list[str] = []
    for i, task in enumerate(items):
        active_i = not task.parked and task.start != task.target
        for z in graph.zone[task.start]:
            j = by_cell.get(z)
            if j is None or j <= i:
                continue
            other = items[j]
            active_j = not other.parked and other.start != other.target
            if policy.applies(active_i, active_j):
                clashes.append(f"{task.name!r} (M{task.start}) and {other.name!r} (M{other.start})")
    if clashes:
        relation = "edge-adjacent" if policy.kind == "edge-adjacent" else "neighbouring"
        raise PlanRequestError(
            f"under the {policy.kind} policy these objects start in {relation} modules, "
            f"which the policy forbids from step 0: {_pairs(clashes)}"
        )


def _check_reachable(problem: PlanProblem) -> None:
    """Parked objects (and, with separate_passive, their zones) may cut the grid apart."""
    if not problem.parked:
        return
    graph, tasks = problem.graph, problem.tasks
    parked = problem.parked_cells
    blocked = set(parked)
    separate = problem.policy.separate_passive
    if separate:
        for cell in parked:
            blocked.update(graph.zone[cell])
    label = [-1] * graph.n
    for seed in range(graph.n):
        if seed in blocked or label[seed] != -1:
            continue
        label[seed] = seed
        queue = deque([seed])
        while queue:
            c = queue.popleft()
            for v in graph.moves[c]:
                if v not in blocked and label[v] == -1:
                    label[v] = seed
                    queue.append(v)
    for i in problem.moving:
        task = tasks[i]
        if task.start == task.target:
            continue
        comp = label[task.start]
        ok = label[task.target] == comp or (
            task.target in blocked and any(label[v] == comp for v in graph.moves[task.target])
        )
        if ok:
            continue
        rim = {v for c in range(graph.n) if label[c] == comp for v in graph.moves[c]} & blocked
        names = [
            t.name
            for t in tasks
            if t.parked
            and (t.start in rim or (separate and not rim.isdisjoint(graph.zone[t.start])))
        ]
        raise PlanRequestError(
            f"object {task.name!r} cannot reach its target M{task.target} from "
            f"M{task.start}: parked object{'s' if len(names) > 1 else ''} {_names(names)} "
            "wall it off"
        )

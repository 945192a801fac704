"""Shared-actuator interference: compensation of the passive modules (paper §IV-E, ours).

Neighbouring modules share their boundary actuators, so an active module (one whose
controller is manipulating an object) also moves the surface of every module that shares an
actuator with it. A *compensation strategy* chooses, at each control step, the heights of the
*free* actuators of the passive modules: the actuators of those modules that no active module
holds (and that no active controller commands). It never changes an active command and always
stays inside the stroke. The result is merged under the active commands by
:func:`compensated_commands`.

Inputs of every strategy (:meth:`Compensation.compensate`):

* ``active``: the active modules; ``commands``: what their controllers command this step
  (actuator → metres from rest). An actuator of an active module missing from ``commands`` is
  taken as level (0), as the episode loop (:mod:`mantagrid.runtime.loop`) does.
* ``passive``: the passive modules to protect. Default: every module that shares an actuator
  with an active module (the first *ring*). The paper compensates only the module carrying the
  stationary object; pass it here to do the same.
* ``reference``: the heights before the disturbance (the surface when the active manipulation
  started; default level). Only ``level`` uses it.
* ``stroke_m``: the actuator stroke ``(lower, upper)`` relative to rest.
* ``occupied``: the modules that carry objects (default: unknown, all weigh the same). Only
  ``level`` uses it, to weigh empty modules by ``empty_weight``.

Strategies (:data:`STRATEGIES`, by name; :func:`get_strategy` with parameter overrides):

``none``
    Free actuators level at 0.
``stabilise`` (paper, adjacent target reaching)
    Free actuators raised to ``height_m``. The paper raises them to 0.35 m on hardware whose
    stroke is 0-0.4 m with 0.2 m as the middle (level) position; on our stroke of ±0.2 m about
    the rest height that is ``0.35 - 0.2 = +0.15`` m, the default.
``mirror`` (paper, perpendicular passing: "the non-shared actuators of the passive module
mirror the passing action")
    Each free actuator copies the command of its mirror image in an active neighbour: its
    reflection across the edge the passive module shares with an edge-adjacent active module
    (actuator row ``r -> 2e - r`` for a shared row ``e``, likewise for columns). A passive
    module with no edge-adjacent active neighbour uses the point reflection through the corner
    it shares with a diagonal active neighbour. Several active neighbours of the same kind, or
    a free actuator of several protected modules: the mean of the mirrored values.
``full-mirror`` / ``half-mirror`` (paper, opposite passing: "non-shared actuators match the
passing height (green actuators)" / "at half the passing height")
    The passing height seen by a passive module is the mean command of its actuators shared
    with active modules (in the paper's opposite pass both shared actuators are at ``h_raise``,
    so it is exactly ``h_raise``); each free actuator takes that height (full) or half of it
    (half), the mean over its protected modules.
``level`` (ours)
    Keep every protected module's *plane* as it was in ``reference``: the least-squares plane
    through the module's four corner heights (the planar model of the surface), written as
    ``z = a + b u + c v`` with ``u, v`` = ±1 at the corners (``a`` the mean height, ``b`` and
    ``c`` the rise from the centre to the right and to the top edge). One bounded
    least-squares problem over all free actuators of all protected modules (a free actuator
    shared by two protected modules is solved jointly), minimising::

        sum over protected modules of (b - b_ref)^2 + (c - c_ref)^2 + offset_weight (a - a_ref)^2

    subject to the stroke. The tilt ``(b, c)`` is what moves an object; the mean height ``a``
    does not in the planar model, so it gets a small weight (default 0.01; 1 gives the plain
    least squares of the fitted plane at the corners, which would refuse to lift the free side
    after a shared edge and so leave the tilt). When ``occupied`` is given, the terms of a
    module without an object are multiplied by ``empty_weight`` (default 0.1), so that a
    compromise between neighbours (a free actuator shared by two of them) favours the module
    whose object is at stake.

    ``rings=k`` protects ``k`` rings: the passive modules and the modules up to ``k - 1``
    steps further out (sharing an actuator step by step, never an active one), all their free
    actuators solved together. On its own this *moves* the disturbance: levelling a ring
    lifts its outer edge, which tilts the next ring. ``contain=True`` holds the free actuators
    shared with the first unprotected ring at their reference heights, so (in the planar
    model) nothing outside the ``k`` rings moves and the step is spread over the protected
    rings (two rings: each tilts by about half).
    When the reference plane is reachable the solution reproduces it (to the solver's ridge,
    ~1e-12 m); otherwise it is the best bounded solution. Remaining freedom (for instance
    ``offset_weight=0`` with three free actuators in one module) is resolved towards the
    reference heights by a ridge of weight ``ridge**2``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Collection, Iterable, Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from mantagrid.errors import ConfigError, ControlError
from mantagrid.layout import Layout

Heights = Mapping[int, float]
FloatArray = NDArray[np.float64]

DEFAULT_STROKE_M: tuple[float, float] = (-0.2, 0.2)
HARDWARE_MIDDLE_M = 0.2
"""The paper's hardware stroke is 0-0.4 m; its level (middle) position is 0.2 m."""
PAPER_STABILISE_HEIGHT_M = round(0.35 - HARDWARE_MIDDLE_M, 9)
"""The paper's 0.35 m on hardware, as a height from rest on our ±0.2 m stroke (+0.15 m)."""

# least-squares plane through the corners (top-left, top-right, bottom-left, bottom-right)
_PLANE_ROWS = np.array(
    [
        [0.25, 0.25, 0.25, 0.25],  # a: mean height
        [-0.25, 0.25, -0.25, 0.25],  # b: rise from the centre to the right edge
        [0.25, 0.25, -0.25, -0.25],  # c: rise from the centre to the top edge
    ]
)


# ----------------------------------------------------------------------------- geometry
@dataclass(frozen=True)
class Plane:
    """Least-squares plane of a module: ``z = offset + rise_x u + rise_y v``, ``u, v = ±1``."""

    offset_m: float
    rise_x_m: float
    """Height change from the module centre to its right (+x) edge."""
    rise_y_m: float
    """Height change from the module centre to its top (+y) edge."""

    def slope(self, pitch_m: float) -> tuple[float, float]:
        """The gradient (dz/dx, dz/dy)."""
        return (2 * self.rise_x_m / pitch_m, 2 * self.rise_y_m / pitch_m)


def module_plane(layout: Layout, module: int, heights: Heights) -> Plane:
    """The least-squares plane through a module's four corner heights (missing = 0)."""
    corners = np.array([float(heights.get(a, 0.0)) for a in layout.actuators_of(module)])
    a, b, c = _PLANE_ROWS @ corners
    return Plane(float(a), float(b), float(c))


def _chebyshev(layout: Layout, m1: int, m2: int) -> int:
    r1, c1 = layout.module_rc(m1)
    r2, c2 = layout.module_rc(m2)
    return max(abs(r1 - r2), abs(c1 - c2))


def neighbour_ring(layout: Layout, active: Collection[int]) -> tuple[int, ...]:
    """Passive modules sharing at least one actuator with an active module, sorted."""
    found = {n for m in active for n in layout.neighbours(m)}
    return tuple(sorted(found - set(active)))


def grow_rings(
    layout: Layout, active: Collection[int], protected: Collection[int], rings: int
) -> tuple[int, ...]:
    """``protected`` and the modules up to ``rings - 1`` further rings out from it (sharing
    an actuator step by step), never an active module; sorted."""
    blocked = set(active)
    current = set(protected)
    frontier = set(protected)
    for _ in range(rings - 1):
        frontier = {n for m in frontier for n in layout.neighbours(m)} - current - blocked
        current |= frontier
    return tuple(sorted(current))


def free_actuators(
    layout: Layout,
    active: Collection[int],
    passive: Iterable[int],
    commanded: Collection[int] = (),
) -> tuple[int, ...]:
    """Actuators of ``passive`` modules held by no active module and not ``commanded``."""
    held = {a for m in active for a in layout.actuators_of(m)} | set(commanded)
    return tuple(sorted({a for m in passive for a in layout.actuators_of(m)} - held))


# ----------------------------------------------------------------------------- solver
def bounded_lstsq(
    matrix: FloatArray,
    rhs: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    *,
    prior: FloatArray | None = None,
    ridge: float = 1e-7,
    tol: float = 1e-13,
) -> FloatArray:
    """``argmin ||M x - r||^2 + ridge^2 ||x - prior||^2`` subject to ``lower <= x <= upper``.

    An active-set method (bounded-variable least squares): solve on the free variables with
    the others held at their bounds, step back to the box when the solution leaves it and fix
    the variable that hit a bound, release the bound variable whose gradient points most into
    the box, until the KKT conditions hold. The ridge makes the problem strictly convex, so
    the minimiser is unique (rank-deficient problems are resolved towards ``prior``).
    """
    m = np.asarray(matrix, dtype=float)
    r = np.asarray(rhs, dtype=float).reshape(-1)
    lo = np.asarray(lower, dtype=float).reshape(-1)
    hi = np.asarray(upper, dtype=float).reshape(-1)
    n = m.shape[1] if m.ndim == 2 else -1
    if m.ndim != 2 or m.shape[0] != r.size or lo.size != n or hi.size != n:
        raise ControlError("bounded_lstsq: matrix, rhs and bounds have inconsistent shapes")
    if np.any(lo > hi) or not (np.all(np.isfinite(m)) and np.all(np.isfinite(r))):
        raise ControlError("bounded_lstsq: needs finite data and lower <= upper")
    if n == 0:
        return np.zeros(0)
    x0 = np.zeros(n) if prior is None else np.asarray(prior, dtype=float).reshape(-1)
    a = np.vstack([m, ridge * np.eye(n)])
    b = np.concatenate([r, ridge * x0])
    x = np.clip(x0, lo, hi)
    free = np.ones(n, dtype=bool)
    for _ in range(10 * n + 50):
        _solve_free(a, b, lo, hi, x, free, tol)
        gradient = a.T @ (a @ x - b)
        push = np.zeros(n)
        at_lo = ~free & (x <= lo)
        at_hi = ~free & (x >= hi)
        push[at_lo] = -gradient[at_lo]  # > 0: the objective falls when x rises off the bound
        push[at_hi] = gradient[at_hi]
        j = int(np.argmax(push))
        if push[j] <= 1e-15:
            return x
        free[j] = True
    raise ControlError("bounded_lstsq did not converge")  # pragma: no cover


def _solve_free(
    a: FloatArray,
    b: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    x: FloatArray,
    free: NDArray[np.bool_],
    tol: float,
) -> None:
    """Inner loop of :func:`bounded_lstsq`: move ``x`` (in place) to the least-squares point
    of the free variables, fixing those that hit a bound on the way."""
    while free.any():
        idx = np.flatnonzero(free)
        target = b - a[:, ~free] @ x[~free]
        z, *_ = np.linalg.lstsq(a[:, idx], target, rcond=None)
        xf, lf, hf = x[idx], lo[idx], hi[idx]
        if np.all(z >= lf - tol) and np.all(z <= hf + tol):
            x[idx] = np.clip(z, lf, hf)
            return
        step = z - xf
        ratios = np.full(idx.size, np.inf)
        below, above = z < lf - tol, z > hf + tol
        ratios[below] = (lf[below] - xf[below]) / step[below]
        ratios[above] = (hf[above] - xf[above]) / step[above]
        alpha = float(np.clip(np.min(ratios), 0.0, 1.0))
        moved = xf + alpha * step
        hit = (below & (moved <= lf + tol)) | (above & (moved >= hf - tol))
        hit[int(np.argmin(ratios))] = True
        moved = np.where(hit & below, lf, np.where(hit & above, hf, moved))
        x[idx] = np.clip(moved, lf, hf)
        free[idx[hit]] = False


# ----------------------------------------------------------------------------- strategies
@dataclass(frozen=True)
class _Problem:
    """The validated inputs of one compensation step."""

    layout: Layout
    active: tuple[int, ...]
    commands: dict[int, float]
    passive: tuple[int, ...]
    reference: dict[int, float]
    stroke: tuple[float, float]
    occupied: frozenset[int] | None = None

    def command(self, actuator: int) -> float:
        """An active actuator's command (level when its controller gave none)."""
        return self.commands.get(actuator, 0.0)

    def free_of(self, module: int) -> tuple[int, ...]:
        return free_actuators(self.layout, self.active, (module,), self.commands)

    def clip(self, value: float) -> float:
        return min(self.stroke[1], max(self.stroke[0], value))


def _module(layout: Layout, module: int) -> int:
    layout.module_rc(module)  # raises LayoutError for an unknown module
    return int(module)


def _actuator(layout: Layout, actuator: int) -> int:
    layout.actuator_rc(actuator)  # raises LayoutError for an unknown actuator
    return int(actuator)


def _validate(
    layout: Layout,
    active: Collection[int],
    commands: Heights,
    passive: Collection[int] | None,
    reference: Heights | None,
    stroke_m: tuple[float, float],
    occupied: Collection[int] | None = None,
) -> _Problem:
    try:
        act = tuple(sorted({_module(layout, m) for m in active}))
        cmd = {_actuator(layout, a): float(h) for a, h in commands.items()}
        ref = {_actuator(layout, a): float(h) for a, h in (reference or {}).items()}
        pas = (
            neighbour_ring(layout, act)
            if passive is None
            else tuple(sorted({_module(layout, m) for m in passive}))
        )
        occ = None if occupied is None else frozenset(_module(layout, m) for m in occupied)
    except (TypeError, ValueError) as exc:  # LayoutError, or a height that is not a number
        raise ControlError(f"compensation: {exc}") from None
    if set(pas) & set(act):
        raise ControlError(
            f"compensation: modules {sorted(set(pas) & set(act))} are both active and passive"
        )
    if not all(math.isfinite(v) for v in (*cmd.values(), *ref.values())):
        raise ControlError("compensation: commands and reference heights must be finite")
    low, high = (float(v) for v in stroke_m)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ControlError(f"compensation: bad stroke {stroke_m!r}; need finite lower < upper")
    return _Problem(layout, act, cmd, pas, ref, (low, high), occ)


@dataclass(frozen=True)
class Compensation(ABC):
    """Base of the strategies: validation, the interface, the record for a run's config."""

    name: ClassVar[str] = ""

    def compensate(
        self,
        layout: Layout,
        active: Collection[int],
        commands: Heights,
        *,
        passive: Collection[int] | None = None,
        reference: Heights | None = None,
        stroke_m: tuple[float, float] = DEFAULT_STROKE_M,
        occupied: Collection[int] | None = None,
    ) -> dict[int, float]:
        """Heights of the free actuators of the passive modules (see the module docstring).

        The keys never include an actuator of an active module or one in ``commands``; the
        values are inside the stroke. With no active module there is nothing to compensate.
        """
        problem = _validate(layout, active, commands, passive, reference, stroke_m, occupied)
        if not problem.active:
            return {}
        out = self._solve(problem)
        return {a: problem.clip(h) for a, h in sorted(out.items())}

    @abstractmethod
    def _solve(self, problem: _Problem) -> dict[int, float]:
        """The strategy's rule on validated inputs."""

    def describe(self) -> dict[str, Any]:
        """Name and parameters, for a run folder's config."""
        return {"strategy": self.name, **asdict(self)}


@dataclass(frozen=True)
class NoCompensation(Compensation):
    """``none``: the free actuators stay level."""

    name: ClassVar[str] = "none"

    def _solve(self, problem: _Problem) -> dict[int, float]:
        free = free_actuators(problem.layout, problem.active, problem.passive, problem.commands)
        return dict.fromkeys(free, 0.0)


@dataclass(frozen=True)
class Stabilise(Compensation):
    """``stabilise``: free actuators at a fixed height (paper: 0.35 m of 0-0.4 m = +0.15 m)."""

    name: ClassVar[str] = "stabilise"
    height_m: float = PAPER_STABILISE_HEIGHT_M

    def __post_init__(self) -> None:
        if not math.isfinite(self.height_m):
            raise ConfigError(f"stabilise height_m={self.height_m!r} must be finite")

    def _solve(self, problem: _Problem) -> dict[int, float]:
        free = free_actuators(problem.layout, problem.active, problem.passive, problem.commands)
        return dict.fromkeys(free, self.height_m)


def _mean_per_actuator(values: Iterable[tuple[int, float]]) -> dict[int, float]:
    sums: dict[int, list[float]] = {}
    for actuator, value in values:
        sums.setdefault(actuator, []).append(value)
    return {a: sum(v) / len(v) for a, v in sums.items()}


def mirror_actuator(layout: Layout, actuator: int, passive: int, active: int) -> int | None:
    """The mirror image of ``actuator`` (of module ``passive``) in module ``active``: across
    their shared edge, or through their shared corner; None if they share nothing."""
    shared = set(layout.actuators_of(passive)) & set(layout.actuators_of(active))
    if not shared or passive == active:
        return None
    rows = {layout.actuator_rc(a)[0] for a in shared}
    cols = {layout.actuator_rc(a)[1] for a in shared}
    r, c = layout.actuator_rc(actuator)
    if len(rows) == 1:  # a horizontal edge or a corner: reflect the row
        r = 2 * next(iter(rows)) - r
    if len(cols) == 1:  # a vertical edge or a corner: reflect the column
        c = 2 * next(iter(cols)) - c
    image = layout.actuator_id(r, c)
    return image if image in layout.actuators_of(active) else None


@dataclass(frozen=True)
class Mirror(Compensation):
    """``mirror``: each free actuator copies its mirror image in an active neighbour."""

    name: ClassVar[str] = "mirror"

    def _solve(self, problem: _Problem) -> dict[int, float]:
        layout = problem.layout
        pairs: list[tuple[int, float]] = []
        for module in problem.passive:
            edge = [m for m in problem.active if layout.are_edge_adjacent(module, m)]
            sources = edge or [m for m in problem.active if m in layout.neighbours(module)]
            for actuator in problem.free_of(module):
                images = [mirror_actuator(layout, actuator, module, m) for m in sources]
                values = [problem.command(i) for i in images if i is not None]
                pairs.append((actuator, sum(values) / len(values) if values else 0.0))
        return _mean_per_actuator(pairs)


@dataclass(frozen=True)
class PassingHeight(Compensation):
    """``full-mirror`` (fraction 1) / ``half-mirror`` (0.5): free actuators at a fraction of
    the mean command of the module's actuators shared with active modules."""

    name: ClassVar[str] = "full-mirror"
    fraction: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.fraction) and 0.0 <= self.fraction <= 2.0):
            raise ConfigError(f"mirror fraction={self.fraction!r} must be in [0, 2]")

    def _solve(self, problem: _Problem) -> dict[int, float]:
        held = {a for m in problem.active for a in problem.layout.actuators_of(m)}
        pairs: list[tuple[int, float]] = []
        for module in problem.passive:
            shared = [a for a in problem.layout.actuators_of(module) if a in held]
            height = sum(problem.command(a) for a in shared) / len(shared) if shared else 0.0
            pairs += [(a, self.fraction * height) for a in problem.free_of(module)]
        return _mean_per_actuator(pairs)


@dataclass(frozen=True)
class HalfPassingHeight(PassingHeight):
    """``half-mirror``: :class:`PassingHeight` at half the passing height."""

    name: ClassVar[str] = "half-mirror"
    fraction: float = 0.5


@dataclass(frozen=True)
class Level(Compensation):
    """``level`` (ours): keep the protected modules' least-squares planes (bounded LSQ)."""

    name: ClassVar[str] = "level"
    rings: int = 1
    contain: bool = False
    offset_weight: float = 0.01
    empty_weight: float = 0.1
    ridge: float = 1e-7

    def __post_init__(self) -> None:
        if not (isinstance(self.rings, int) and 1 <= self.rings <= 8):
            raise ConfigError(f"level rings={self.rings!r} must be an integer in 1..8")
        if not isinstance(self.contain, bool):
            raise ConfigError(f"level contain={self.contain!r} must be true or false")
        if not (math.isfinite(self.offset_weight) and self.offset_weight >= 0):
            raise ConfigError(f"level offset_weight={self.offset_weight!r} must be >= 0")
        if not (math.isfinite(self.empty_weight) and 0 < self.empty_weight <= 1):
            raise ConfigError(f"level empty_weight={self.empty_weight!r} must be in (0, 1]")
        if not (math.isfinite(self.ridge) and 0 < self.ridge <= 1e-2):
            raise ConfigError(f"level ridge={self.ridge!r} must be in (0, 0.01]")

    def protected(self, problem: _Problem) -> tuple[int, ...]:
        """The modules whose planes are kept: the passive ones and ``rings - 1`` rings more."""
        return grow_rings(problem.layout, problem.active, problem.passive, self.rings)

    def _solve(self, problem: _Problem) -> dict[int, float]:
        layout = problem.layout
        modules = self.protected(problem)
        free = free_actuators(layout, problem.active, modules, problem.commands)
        held: dict[int, float] = {}
        if self.contain:
            outer = neighbour_ring(layout, (*problem.active, *modules))
            boundary = {a for m in outer for a in layout.actuators_of(m)}
            held = {a: problem.reference.get(a, 0.0) for a in free if a in boundary}
            free = tuple(a for a in free if a not in boundary)
        if not free:
            return held
        column = {a: i for i, a in enumerate(free)}
        weights = np.array([math.sqrt(self.offset_weight), 1.0, 1.0])
        rows: list[FloatArray] = []
        rhs: list[float] = []
        for module in modules:
            empty = problem.occupied is not None and module not in problem.occupied
            scale = math.sqrt(self.empty_weight) if empty else 1.0
            corners = layout.actuators_of(module)
            ref = np.array([problem.reference.get(a, 0.0) for a in corners])
            fixed = np.array(
                [
                    0.0 if a in column else held[a] if a in held else problem.command(a)
                    for a in corners
                ]
            )
            for k in range(3):
                row = np.zeros(len(free))
                for j, actuator in enumerate(corners):
                    if actuator in column:
                        row[column[actuator]] += _PLANE_ROWS[k, j]
                rows.append(scale * weights[k] * row)
                rhs.append(float(scale * weights[k] * (_PLANE_ROWS[k] @ (ref - fixed))))
        low, high = problem.stroke
        prior = np.array([problem.reference.get(a, 0.0) for a in free])
        x = bounded_lstsq(
            np.array(rows),
            np.array(rhs),
            np.full(len(free), low),
            np.full(len(free), high),
            prior=prior,
            ridge=self.ridge,
        )
        return {**held, **{a: float(v) for a, v in zip(free, x, strict=True)}}


STRATEGIES: dict[str, Compensation] = {
    s.name: s
    for s in (
        NoCompensation(),
        Stabilise(),
        Mirror(),
        PassingHeight(),
        HalfPassingHeight(),
        Level(),
    )
}
"""Every strategy by name, with its default parameters."""


def get_strategy(name: str, **params: Any) -> Compensation:
    """The strategy called ``name``, with some parameters changed (``level``, ``rings=2``)."""
    try:
        base = STRATEGIES[name]
    except KeyError:
        raise ConfigError(
            f"unknown compensation strategy {name!r}; available: {', '.join(STRATEGIES)}"
        ) from None
    allowed = {f.name for f in fields(base)}
    unknown = sorted(set(params) - allowed)
    if unknown:
        raise ConfigError(
            f"strategy {name!r} has no parameter {', '.join(unknown)}; "
            f"it takes: {', '.join(sorted(allowed)) or 'none'}"
        )
    return replace(base, **params)


def compensated_commands(
    strategy: Compensation,
    layout: Layout,
    active: Collection[int],
    commands: Heights,
    *,
    passive: Collection[int] | None = None,
    reference: Heights | None = None,
    stroke_m: tuple[float, float] = DEFAULT_STROKE_M,
    occupied: Collection[int] | None = None,
) -> dict[int, float]:
    """The active ``commands`` (untouched) merged over the strategy's compensation."""
    extra = strategy.compensate(
        layout,
        active,
        commands,
        passive=passive,
        reference=reference,
        stroke_m=stroke_m,
        occupied=occupied,
    )
    return {**extra, **{int(a): float(h) for a, h in commands.items()}}

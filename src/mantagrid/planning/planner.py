"""The multi-object module-level planner: :func:`plan`.

Method (see ``docs/planning.md``):

1. :func:`~mantagrid.planning.problem.build_problem` checks the request
   (:class:`~mantagrid.errors.PlanRequestError` names the objects at fault).
2. **Prioritized planning**: objects are planned one at a time with space-time A*
   (:mod:`~mantagrid.planning.space_time_astar`) against a reservation table of the objects
   planned before them, each reserving its target for the rest of time after it arrives (a
   later object may not pass through an earlier one's target after that arrival, and an
   object only arrives once nothing planned uses its target any more). The order is by
   increasing Manhattan distance (ties by request order): objects that arrive early claim
   their targets early, so later ones rarely wait for a target to clear (on random 32x32
   requests the sum of costs came out ~2% above the Manhattan bound, against ~19% for
   longest-first). With nothing in the way every object gets a shortest path.
3. If an object cannot be planned, **restarts** move that object to the front of the order
   (adaptive priorities); an order already tried is replaced by a seeded shuffle.
4. If every restart fails, the complete **LaCAM** search (:mod:`~mantagrid.planning.lacam`)
   plans all moving objects together.

Every plan is checked against the rules (:mod:`~mantagrid.planning.validate`) before it is
returned. Everything is deterministic: orders are sorted with explicit keys, the shuffles
use ``random.Random(seed)``, and the search limits are counts, not times.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass, field

from mantagrid.dead_actuators import DeadActuators
from mantagrid.errors import InfeasiblePlanError, PlanningError
from mantagrid.layout import Layout
from mantagrid.planning.lacam import lacam
from mantagrid.planning.problem import PlanProblem, PlanTask, SeparationPolicy, build_problem
from mantagrid.planning.space_time_astar import Reservations, space_time_astar
from mantagrid.planning.validate import plan_violations


@dataclass(frozen=True)
class PlannerLimits:
    """Search limits (all counts, so that plans do not depend on the machine's speed).

    ``max_expansions``: A* expansions per object and attempt (default ``max(2000, 10 *
    modules)``); ``restarts``: prioritized attempts after the first; ``fallback_budget``: object
    search steps the LaCAM fallback may take (about 1-3 s per million on one core);
    ``use_fallback``: False to stop after prioritized planning; ``seed``: for the shuffles.
    """

    max_expansions: int | None = None
    restarts: int = 20
    fallback_budget: int = 1_000_000
    seed: int = 0
    use_fallback: bool = True


@dataclass(frozen=True)
class Plan:
    """A conflict-free plan.

    ``paths[name][t]`` is the module of object ``name`` at step ``t`` for ``t = 0..makespan``
    (every path, parked ones included, has ``makespan + 1`` entries; a wait repeats the
    module; a finished object stays in its target). ``costs[name]`` is the step at which a
    moving object last arrives at its target (0 if it starts there and never leaves; waits
    count); parked objects have no cost. ``makespan`` is the largest cost (0 with nothing to
    move) and ``sum_of_costs`` the sum of the costs of the moving objects. ``method`` says
    which stage found the plan: ``prioritized``, ``prioritized (restart k)`` or ``lacam``.
    """

    grid: str
    policy: SeparationPolicy
    tasks: tuple[PlanTask, ...]
    paths: dict[str, list[int]]
    costs: dict[str, int]
    makespan: int
    sum_of_costs: int
    method: str
    lower_bound: int = field(default=0)
    """Sum over moving objects of the Manhattan distance start -> target."""

    def to_dict(self) -> dict[str, object]:
        """The JSON shape of ``mantagrid plan --json``."""
        return {
            "policy": self.policy.kind,
            "makespan": self.makespan,
            "sum_of_costs": self.sum_of_costs,
            "paths": [{"object": t.name, "modules": list(self.paths[t.name])} for t in self.tasks],
        }


def plan(
    layout: Layout,
    tasks: Sequence[PlanTask],
    policy: SeparationPolicy | str = "same-module",
    *,
    limits: PlannerLimits | None = None,
    dead: DeadActuators | None = None,
) -> Plan:
    """Plan every object of ``tasks`` to its target on ``layout`` under ``policy``.

    Raises :class:`~mantagrid.errors.PlanRequestError` for an ill-posed request and
    :class:`~mantagrid.errors.InfeasiblePlanError` when no plan exists or none was found
    within ``limits``; both name the objects concerned. With ``dead`` actuators no move
    uses a pass that would move one (:class:`~mantagrid.errors.RouteBlockedError` when an
    object is cut off from its target).
    """
    lim = limits if limits is not None else PlannerLimits()
    problem = build_problem(layout, tasks, policy, dead)
    paths, method = _prioritized_with_restarts(problem, lim)
    if paths is None:
        if not lim.use_fallback:
            raise InfeasiblePlanError(
                f"prioritized planning failed for {method} and the fallback is disabled"
            )
        configs = lacam(problem, budget=lim.fallback_budget, seed=lim.seed)
        paths = {a: [q[k] for q in configs] for k, a in enumerate(problem.moving)}
        method = "lacam"
    result = _assemble(problem, paths, method)
    problems = plan_violations(problem, result.paths)
    if problems:  # a bug, never a user error
        raise PlanningError(f"internal error: the {method} plan breaks the rules: {problems[0]}")
    return result


def _initial_order(problem: PlanProblem) -> list[int]:
    tasks, graph = problem.tasks, problem.graph
    return sorted(
        problem.moving,
        key=lambda i: (graph.manhattan(tasks[i].start, tasks[i].target), i),
    )


def _prioritized_with_restarts(
    problem: PlanProblem, lim: PlannerLimits
) -> tuple[dict[int, list[int]] | None, str]:
    """Paths by task index and the method name, or (None, names of the failed objects)."""
    order = _initial_order(problem)
    rng = random.Random(lim.seed)
    tried: set[tuple[int, ...]] = set()
    failed: list[str] = []
    max_exp = lim.max_expansions
    if max_exp is None:
        max_exp = max(2000, 10 * problem.graph.n)
    for attempt in range(lim.restarts + 1):
        tried.add(tuple(order))
        paths, bad = _prioritized(problem, order, max_exp)
        if paths is not None:
            return paths, "prioritized" if attempt == 0 else f"prioritized (restart {attempt})"
        name = problem.tasks[bad].name
        if name not in failed:
            failed.append(name)
        order = [bad] + [i for i in order if i != bad]
        for _ in range(20):
            if tuple(order) not in tried:
                break
            rng.shuffle(order)
        else:
            break  # (nearly) every order was tried already
    return None, ", ".join(repr(n) for n in failed)


def _prioritized(
    problem: PlanProblem, order: Sequence[int], max_expansions: int
) -> tuple[dict[int, list[int]] | None, int]:
    """One prioritized pass: paths by task index, or (None, the object that failed)."""
    tasks, graph = problem.tasks, problem.graph
    res = Reservations(graph, problem.policy)
    for i in problem.parked:
        res.add_parked(tasks[i].start)
    res.start_block = {tasks[i].start for i in order}
    paths: dict[int, list[int]] = {}
    for i in order:
        task = tasks[i]
        res.start_block.discard(task.start)
        path = space_time_astar(graph, res, task.start, task.target, max_expansions=max_expansions)
        if path is None:
            return None, i
        res.add_path(i, path, task.target)
        paths[i] = path
    return paths, -1


def _assemble(problem: PlanProblem, by_index: dict[int, list[int]], method: str) -> Plan:
    tasks = problem.tasks
    costs: dict[str, int] = {}
    for i in problem.moving:
        path, goal = by_index[i], tasks[i].target
        arrive = len(path) - 1
        while arrive > 0 and path[arrive - 1] == goal:
            arrive -= 1
        costs[tasks[i].name] = arrive
    makespan = max(costs.values(), default=0)
    paths: dict[str, list[int]] = {}
    for i, task in enumerate(tasks):
        if task.parked:
            paths[task.name] = [task.start] * (makespan + 1)
            continue
        path = by_index[i][: makespan + 1]
        paths[task.name] = path + [task.target] * (makespan + 1 - len(path))
    return Plan(
        grid=problem.layout.grid,
        policy=problem.policy,
        tasks=tasks,
        paths=paths,
        costs=costs,
        makespan=makespan,
        sum_of_costs=sum(costs.values()),
        method=method,
        lower_bound=sum(
            problem.graph.manhattan(tasks[i].start, tasks[i].target) for i in problem.moving
        ),
    )

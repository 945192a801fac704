"""The complete fallback: LaCAM (lazy constraints addition search, Okumura, AAAI 2023).

LaCAM searches the space of *configurations* (the module of every moving object at one
step) depth-first, remembering every configuration it has reached. Each configuration
grows a lazy tree of low-level constraints ("object ``i`` goes to module ``v`` next"), one
more object per level, breadth-first; a constraint node that already breaks a rule is
pruned together with all its refinements. Every constraint node examined is handed to a
configuration generator that assigns the other objects:

* PIBT-style: objects in priority order (PIBT priorities: +1 per step away from the
  target) take the neighbour closest to their target (BFS distance around parked objects);
* priority inheritance: an object may push objects not assigned yet out of its way, namely
  the occupant of the module it wants (only with ``follow`` on) and any object that would
  be too close to it under the policy if it stayed; with ``follow`` off it may instead ask
  the occupant of the module it wants to move away this step, so that it can enter next
  step. A pushed object that cannot move is not pushed again in that step, and the
  generator gives up after ``40 * objects + 100`` candidate checks (it is only a
  heuristic).

A generator failure loses only that constraint node: deeper constraint nodes still
enumerate every successor configuration, and a fully constrained node is just checked, so
the search is **complete**. It finds a plan whenever one exists and proves that none exists
when the finite configuration space is exhausted. Its budget is counted in search steps
(one per object for every constraint node examined, plus one per candidate the generator
weighs; deterministic): on large infeasible or very hard requests it stops with an
:class:`InfeasiblePlanError` that says the budget ran out, not that no plan exists.

All the rules of :mod:`mantagrid.planning.problem` are enforced on every transition: vertex,
swap, follow, and the policy's separation with the activity flags of the new configuration.
Parked objects never move. The plan found is valid but not optimal (often long); the
planner uses this only when prioritized planning failed.
"""

from __future__ import annotations

import random
from collections import deque

from mantagrid.errors import InfeasiblePlanError
from mantagrid.planning.problem import PlanProblem

_INF = 1 << 30
_MAX_NAMED = 8
_MAX_PUSH = 64  # longest chain of objects pushed aside in one step

Constraint = tuple[tuple[int, ...], tuple[int, ...]]


class _Node:
    """A high-level node: one configuration, its parent and its constraint tree."""

    __slots__ = ("config", "occ", "order", "parent", "priority", "tree")

    def __init__(
        self,
        config: tuple[int, ...],
        parent: _Node | None,
        priority: tuple[float, ...],
    ) -> None:
        self.config = config
        self.parent = parent
        self.priority = priority
        self.order = tuple(sorted(range(len(config)), key=lambda i: (-priority[i], i)))
        self.occ = {c: i for i, c in enumerate(config)}
        self.tree: deque[Constraint] = deque([((), ())])


def _distances(
    problem: PlanProblem, goal: int, parked: frozenset[int], halo: set[int]
) -> list[int]:
    """BFS steps from every module to ``goal`` through modules an active object may use."""
    dist = [_INF] * problem.graph.n
    dist[goal] = 0
    queue = deque([goal])
    moves = problem.graph.moves
    while queue:
        c = queue.popleft()
        d = dist[c] + 1
        for v in moves[c]:
            if dist[v] == _INF and v not in parked and v not in halo:
                dist[v] = d
                queue.append(v)
    return dist


def _goal_distances(problem: PlanProblem, goals: tuple[int, ...]) -> list[list[int]]:
    """For each moving object, BFS steps to its target around the parked objects (and their
    separation zones, when the policy separates passive objects)."""
    parked = problem.parked_cells
    halo: set[int] = set()
    if problem.policy.separate_passive:
        for p in parked:
            halo.update(problem.graph.zone[p])
    return [_distances(problem, goal, parked, halo) for goal in goals]


def _aged(parent: _Node, config: tuple[int, ...], goals: tuple[int, ...]) -> tuple[float, ...]:
    """PIBT priorities: +1 per step away from the target, back to the tie-breaker there."""
    return tuple(
        p % 1.0 if config[i] == goals[i] else p + 1.0 for i, p in enumerate(parent.priority)
    )


class _Generator:
    """The configuration generator: the next module of every moving object for one node.

    :meth:`load` assigns the objects a constraint node fixes, :meth:`complete` the others
    (PIBT-style, with priority inheritance); :attr:`effort` counts the candidates weighed
    since the last :meth:`load`.
    """

    __slots__ = (
        "assigned",
        "both_active",
        "busy",
        "dist",
        "effort",
        "effort_cap",
        "follow",
        "goals",
        "moves",
        "nxt",
        "rng",
        "separate",
        "stuck",
        "taken",
        "zone",
    )

    def __init__(
        self,
        problem: PlanProblem,
        goals: tuple[int, ...],
        dist: list[list[int]],
        rng: random.Random,
    ) -> None:
        policy = problem.policy
        m = len(goals)
        self.moves, self.zone = problem.graph.moves, problem.graph.zone
        self.follow = policy.follow
        self.separate = policy.kind != "same-module"
        self.both_active = not policy.separate_passive
        self.goals, self.dist, self.rng = goals, dist, rng
        self.nxt = [-1] * m
        self.taken: dict[int, int] = {}
        self.assigned: list[int] = []
        self.busy = [False] * m  # choosing, while it asks an occupant to make way (not pushable)
        self.stuck = [False] * m  # failed to make way once in this step: not pushed again
        self.effort = 0  # candidate checks in this step, capped: the generator is a heuristic
        self.effort_cap = 40 * m + 100

    def check(self, i: int, v: int, here: tuple[int, ...], occ: dict[int, int]) -> list[int] | None:
        """None if ``i`` may not take ``v``; else the unassigned objects it must push away."""
        taken = self.taken
        if self.dist[i][v] >= _INF or v in taken:
            return None
        nxt = self.nxt
        pushed: list[int] = []
        if v != here[i]:
            j = occ.get(v)
            if j is not None:
                if not self.follow or nxt[j] == here[i]:
                    return None  # follow not allowed, or a swap
                if nxt[j] == -1:
                    pushed.append(j)
        if self.separate:
            goals, both_active, busy = self.goals, self.both_active, self.busy
            active = v != goals[i]
            for z in self.zone[v]:
                k = taken.get(z)
                if k is not None:
                    other = nxt[k] != goals[k]
                    if (active and other) if both_active else (active or other):
                        return None
                    continue
                k = occ.get(z)  # not assigned yet: it would have to move away
                if k is None or k == i or nxt[k] != -1 or busy[k]:
                    continue  # (a busy object checks against us when it chooses)
                other = z != goals[k]
                if (active and other) if both_active else (active or other):
                    pushed.append(k)
        return pushed

    def _undo_to(self, mark: int) -> None:
        assigned, nxt, taken = self.assigned, self.nxt, self.taken
        while len(assigned) > mark:
            k = assigned.pop()
            del taken[nxt[k]]
            nxt[k] = -1

    def _make_way(
        self, i: int, j: int, here: tuple[int, ...], occ: dict[int, int], depth: int
    ) -> None:
        """Ask ``j``, in the module ``i`` wants, to move away now (``i`` enters next step)."""
        mark = len(self.assigned)
        self.busy[i] = True
        if not self._assign(j, here, occ, depth + 1, True):
            self._undo_to(mark)
            self.stuck[j] = True
        self.busy[i] = False

    def _assign(
        self, i: int, here: tuple[int, ...], occ: dict[int, int], depth: int, must_move: bool
    ) -> bool:
        """Choose ``i``'s next module (pushing objects aside as needed); False if none."""
        nxt, stuck = self.nxt, self.stuck
        di = self.dist[i]
        stay = here[i]
        rng = self.rng
        cands = sorted(
            self.moves[stay], key=lambda v: (di[v], v in occ and v != stay, rng.random())
        )
        for v in cands:
            if v == stay and must_move:
                continue
            self.effort += 1
            if self.effort > self.effort_cap:
                return False
            if not self.follow and v != stay and di[v] < di[stay] and depth < _MAX_PUSH:
                j = occ.get(v)
                if j is not None and nxt[j] == -1 and not self.busy[j] and not stuck[j]:
                    self._make_way(i, j, here, occ, depth)
                    continue
            pushed = self.check(i, v, here, occ)
            if pushed is None or (pushed and depth >= _MAX_PUSH):
                continue
            if any(stuck[k] for k in pushed):
                continue  # already failed to move once in this step
            mark = len(self.assigned)
            nxt[i] = v
            self.taken[v] = i
            self.assigned.append(i)
            for k in pushed:
                if nxt[k] == -1 and not self._assign(k, here, occ, depth + 1, True):
                    stuck[k] = True
                    self._undo_to(mark)
                    break
            else:
                return True
        return False

    def load(self, node: _Node, who: tuple[int, ...], where: tuple[int, ...]) -> bool:
        """Assign the constrained objects; False if the constraints contradict the rules."""
        here, occ = node.config, node.occ
        nxt, taken, assigned = self.nxt, self.taken, self.assigned
        stuck = self.stuck
        self._undo_to(0)
        self.effort = 0
        for i in range(len(stuck)):
            stuck[i] = False
        for i, v in zip(who, where, strict=True):
            if self.check(i, v, here, occ) is None:
                return False
            nxt[i] = v
            taken[v] = i
            assigned.append(i)
        return True

    def complete(self, node: _Node) -> tuple[int, ...] | None:
        """Assign every other object (after :meth:`load`)."""
        here, occ = node.config, node.occ
        nxt, assign = self.nxt, self._assign
        for i in node.order:
            if nxt[i] == -1 and not assign(i, here, occ, 0, False):
                return None
        return tuple(nxt)


def _refine(
    node: _Node, who: tuple[int, ...], where: tuple[int, ...], gen: _Generator, rng: random.Random
) -> None:
    """Queue the constraint nodes one level below ``(who, where)``: the next object in
    ``node``'s order, at each module it may take (in random order)."""
    depth = len(who)
    if depth < len(node.config):
        i = node.order[depth]
        here, occ = node.config, node.occ
        cands = [v for v in gen.moves[here[i]] if gen.check(i, v, here, occ) is not None]
        rng.shuffle(cands)
        for v in cands:
            node.tree.append(((*who, i), (*where, v)))


def lacam(problem: PlanProblem, *, budget: int, seed: int = 0) -> list[tuple[int, ...]]:
    """Configurations ``Q_0 .. Q_T`` of the moving objects (``problem.moving`` order).

    ``Q_0`` is the starts, ``Q_T`` the targets. Raises :class:`InfeasiblePlanError` naming the
    objects that could not all reach their targets (proved, or the ``budget`` of object
    search steps ran out).
    """
    agents = problem.moving
    m = len(agents)
    starts = tuple(problem.tasks[a].start for a in agents)
    goals = tuple(problem.tasks[a].target for a in agents)
    dist = _goal_distances(problem, goals)
    rng = random.Random(seed)  # one stream for the generator and the refinements
    gen = _Generator(problem, goals, dist, rng)

    def score(config: tuple[int, ...]) -> int:
        return sum(dist[i][config[i]] for i in range(m))

    span = max(1, max((dist[i][starts[i]] for i in range(m)), default=1))
    root = _Node(starts, None, tuple(dist[i][starts[i]] / (span + 1) for i in range(m)))
    explored: dict[tuple[int, ...], _Node] = {starts: root}
    stack = [root]
    work = 0
    best, best_score = starts, score(starts)
    while stack:
        node = stack[-1]
        if node.config == goals:
            return _unwind(node)
        if not node.tree:
            stack.pop()
            continue
        who, where = node.tree.popleft()
        work += m
        if not gen.load(node, who, where):
            continue  # no successor obeys these constraints, nor any refinement of them
        _refine(node, who, where, gen, rng)
        if work > budget:
            raise InfeasiblePlanError(
                f"no plan found within the fallback search budget ({budget} search "
                f"steps, {len(explored)} configurations); objects not at their targets "
                f"in the best configuration reached: {_named(problem, best, goals)}"
            )
        config = gen.complete(node)
        work += gen.effort
        if config is None:
            continue
        child = explored.get(config)
        if child is None:
            child = explored[config] = _Node(config, node, _aged(node, config, goals))
            child_score = score(config)
            if child_score < best_score:
                best, best_score = config, child_score
        stack.append(child)
    raise InfeasiblePlanError(
        f"no plan exists: the complete search exhausted all {len(explored)} reachable "
        f"configurations under the {problem.policy.kind} policy; objects that cannot all "
        f"reach their targets: {_named(problem, best, goals)}"
    )


def _named(problem: PlanProblem, config: tuple[int, ...], goals: tuple[int, ...]) -> str:
    names = [problem.tasks[a].name for i, a in enumerate(problem.moving) if config[i] != goals[i]]
    shown = ", ".join(repr(n) for n in names[:_MAX_NAMED])
    return shown + (f" and {len(names) - _MAX_NAMED} more" if len(names) > _MAX_NAMED else "")


def _unwind(node: _Node) -> list[tuple[int, ...]]:
    configs: list[tuple[int, ...]] = []
    cur: _Node | None = node
    while cur is not None:
        configs.append(cur.config)
        cur = cur.parent
    configs.reverse()
    return configs

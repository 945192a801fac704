"""Space-time A* for one object against a reservation table of objects planned before it.

States are ``(module, t)`` packed as the int ``t * n + module``; the cost of reaching a
state is ``t`` (every step, move or wait, costs 1), so a state's cost is fixed by its time
and the first time it is generated is the best: no decrease-key, no re-expansion. The heap
holds single ints ``f | (T - t) | module`` (bit fields): ordered by ``f = t + h`` (Manhattan
distance, admissible and consistent), then by larger ``t`` (go deeper on ties, so with
nothing in the way exactly the ``d + 1`` states of one shortest path are expanded), then by
the lower module id. No per-node objects are allocated.

The :class:`Reservations` hold, for the objects already planned (keys ``t * n + module``):

* ``occ``: who is where at each step up to its arrival;
* ``perm_from[m]``: the step from which module ``m`` is held for the rest of time (a planned
  object's target from its arrival, a parked object's module from step 0);
* ``act_zone``: modules inside the separation zone of an active planned object at a step;
* ``pas_zone`` / ``pas_perm_from``: the same for passive objects (only kept when the policy
  separates passive objects too);
* ``last_busy[m]``: the last step at which anything planned uses module ``m`` in a way that
  would forbid an object resting there; an object may arrive at its target only after it;
* ``start_block``: modules that objects not planned yet occupy at step 0 (a fact that the
  no-follow rule makes binding for step 1).

The search is complete for its single object against these reservations up to a horizon of
``(last reserved step) + (number of modules) + 1`` steps (after the last reservation the
world is static), and gives up after ``max_expansions`` expansions (a count, so it stays
deterministic).
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

from mantagrid.planning.problem import GridGraph, SeparationPolicy

NEVER = 1 << 40
"""A ``perm_from`` value meaning "never held"."""

_TB = 22  # bits for the time field of a heap entry
_TMASK = (1 << _TB) - 1


class Reservations:
    """What the objects planned so far occupy in space-time (see the module docstring)."""

    def __init__(self, graph: GridGraph, policy: SeparationPolicy) -> None:
        self.graph = graph
        self.policy = policy
        n = graph.n
        self.occ: dict[int, int] = {}
        self.perm_from: list[int] = [NEVER] * n
        self.act_zone: set[int] = set()
        self.pas_zone: set[int] = set()
        self.pas_perm_from: list[int] = [NEVER] * n
        self.last_busy: list[int] = [-1] * n
        self.start_block: set[int] = set()
        self.t_max = 0

    def add_parked(self, module: int) -> None:
        """A parked object holds ``module`` (and, if passive objects are separated, its zone)."""
        self.perm_from[module] = 0
        if self.policy.separate_passive:
            for z in self.graph.zone[module]:
                self.pas_perm_from[z] = 0

    def add_path(self, agent: int, path: Sequence[int], goal: int) -> None:
        """Reserve ``path[t]`` for ``t = 0..len-1`` and ``goal`` from the last step on."""
        n = self.graph.n
        zone = self.graph.zone
        occ, last_busy = self.occ, self.last_busy
        separate_passive = self.policy.separate_passive
        for t, c in enumerate(path):
            key = t * n
            occ[key + c] = agent
            if last_busy[c] < t:
                last_busy[c] = t
            if not zone[c]:
                continue
            if c != goal:
                for z in zone[c]:
                    self.act_zone.add(key + z)
                    if separate_passive and last_busy[z] < t:
                        last_busy[z] = t
            elif separate_passive:
                for z in zone[c]:
                    self.pas_zone.add(key + z)
        arrival = len(path) - 1
        self.perm_from[goal] = arrival
        if separate_passive:
            for z in zone[goal]:
                if self.pas_perm_from[z] > arrival:
                    self.pas_perm_from[z] = arrival
        self.t_max = max(self.t_max, arrival)


def space_time_astar(
    graph: GridGraph,
    res: Reservations,
    start: int,
    goal: int,
    *,
    max_expansions: int,
) -> list[int] | None:
    """The fastest path ``start -> goal`` that respects ``res`` and then rests at ``goal``.

    Returns the modules at steps ``0..arrival`` (the object stays at ``goal`` afterwards), or
    None when the horizon or ``max_expansions`` is exhausted. The start state itself is
    assumed valid (the request checks step 0).
    """
    n = graph.n
    policy = res.policy
    follow = policy.follow
    separate = policy.kind != "same-module"
    separate_passive = policy.separate_passive
    occ, perm_from = res.occ, res.perm_from
    act_zone, pas_zone, pas_perm_from = res.act_zone, res.pas_zone, res.pas_perm_from
    start_block = res.start_block
    moves, row, col = graph.moves, graph.row, graph.col
    gr, gc = row[goal], col[goal]
    goal_after = res.last_busy[goal]
    if perm_from[goal] < NEVER:
        return None
    horizon = max(res.t_max, goal_after) + n + 1
    cb = max(1, n.bit_length())
    cmask = (1 << cb) - 1
    fshift = cb + _TB

    parent: dict[int, int] = {start: -1}
    h0 = abs(row[start] - gr) + abs(col[start] - gc)
    heap = [(h0 << fshift) | (_TMASK << cb) | start]
    pop, push = heapq.heappop, heapq.heappush
    expansions = 0
    while heap:
        item = pop(heap)
        c = item & cmask
        t = _TMASK - ((item >> cb) & _TMASK)
        if c == goal and t > goal_after:
            return _unwind(parent, t * n + c, n)
        if t >= horizon:
            continue
        expansions += 1
        if expansions > max_expansions:
            return None
        t1 = t + 1
        base0 = t * n
        base1 = base0 + n
        state = base0 + c
        for v in moves[c]:
            s = base1 + v
            if s in parent or s in occ or perm_from[v] <= t1:
                continue
            if v != c:
                if follow:
                    j = occ.get(base0 + v)
                    if j is not None and occ.get(base1 + c) == j:
                        continue  # swap
                elif (base0 + v) in occ or (base1 + c) in occ or (t == 0 and v in start_block):
                    continue  # would follow, or be followed (permanent holds: see above)
            if separate:
                if v != goal:
                    if s in act_zone:
                        continue
                    if separate_passive and (s in pas_zone or pas_perm_from[v] <= t1):
                        continue
                elif separate_passive and s in act_zone:
                    continue
            parent[s] = state
            f = t1 + abs(row[v] - gr) + abs(col[v] - gc)
            push(heap, (f << fshift) | ((_TMASK - t1) << cb) | v)
    return None


def _unwind(parent: dict[int, int], state: int, n: int) -> list[int]:
    path: list[int] = []
    while state != -1:
        path.append(state % n)
        state = parent[state]
    path.reverse()
    return path

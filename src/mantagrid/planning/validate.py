"""An executable statement of the plan rules: :func:`plan_violations`.

The planner runs every plan it found through this check before returning it (a failure is
an internal error). The rules are those of :mod:`mantagrid.planning.problem`: right starts
and ends, equal lengths, 4-connected moves or waits, parked objects still, and at every step
the vertex, swap, follow and separation rules with the activity flags of that step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from mantagrid.planning.problem import PlanProblem

_MAX_REPORTED = 20


def plan_violations(problem: PlanProblem, paths: Mapping[str, Sequence[int]]) -> list[str]:
    """Every broken rule as a sentence (at most 20); an empty list for a valid plan."""
    tasks, graph, policy = problem.tasks, problem.graph, problem.policy
    out: list[str] = []
    names = [t.name for t in tasks]
    missing = [n for n in names if n not in paths]
    if missing or len(paths) != len(names):
        return [f"paths do not match the objects (missing {missing})"]
    seqs = [list(paths[n]) for n in names]
    lengths = {len(s) for s in seqs}
    if len(lengths) > 1 or 0 in lengths:
        return [f"paths must all have the same non-zero length, got {sorted(lengths)}"]
    steps = lengths.pop() if lengths else 1
    for task, seq in zip(tasks, seqs, strict=True):
        if seq[0] != task.start or seq[-1] != task.target:
            out.append(f"{task.name!r} goes M{seq[0]} -> M{seq[-1]}, not its start and target")
        if task.parked and any(c != task.start for c in seq):
            out.append(f"parked {task.name!r} moves")
        for t in range(1, steps):
            if not 0 <= seq[t] < graph.n or seq[t] not in graph.moves[seq[t - 1]]:
                out.append(f"{task.name!r} jumps M{seq[t - 1]} -> M{seq[t]} at step {t}")
                break
    if out:
        return out[:_MAX_REPORTED]
    parked = {tasks[i].start: i for i in problem.parked}
    moving = problem.moving
    goal = [t.target for t in tasks]
    zone = graph.zone
    is_moving = [not t.parked for t in tasks]
    prev: dict[int, int] = {}
    for t in range(steps):
        occ: dict[int, int] = dict(parked)
        for i in moving:
            c = seqs[i][t]
            j = occ.get(c)
            if j is not None:
                out.append(f"{names[j]!r} and {names[i]!r} both in M{c} at step {t}")
            occ[c] = i
        if t > 0:
            for i in moving:
                a, b = seqs[i][t - 1], seqs[i][t]
                if a == b:
                    continue
                j = prev.get(b)
                if j is None or j == i:
                    continue
                if seqs[j][t] == a:
                    out.append(f"{names[i]!r} and {names[j]!r} swap M{a} <-> M{b} at step {t}")
                elif not policy.follow:
                    out.append(
                        f"{names[i]!r} enters M{b} at step {t} as {names[j]!r} leaves it "
                        "(follow is off)"
                    )
        for i in moving:
            c = seqs[i][t]
            active = c != goal[i]
            for z in zone[c]:
                j = occ.get(z)
                if j is None or (is_moving[j] and j < i):
                    continue
                other = is_moving[j] and seqs[j][t] != goal[j]
                if policy.applies(active, other):
                    out.append(
                        f"{names[i]!r} (M{c}) and {names[j]!r} (M{z}) too close at step {t} "
                        f"under {policy.kind}"
                    )
        if len(out) >= _MAX_REPORTED:
            break
        prev = occ
    return out[:_MAX_REPORTED]

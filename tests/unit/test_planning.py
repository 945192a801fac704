"""The multi-object module planner: rules, costs, errors, determinism.

Plans are checked by :func:`assert_valid_plan`, written here from the rules in
``docs/planning.md`` and independent of the planner's own bookkeeping (it does not use
``mantagrid.planning.validate``); :func:`reference_makespan` is an exhaustive breadth-first
search over joint configurations for tiny requests.
"""

from __future__ import annotations

import collections
import itertools
import os
import random
import subprocess
import sys
from collections.abc import Sequence

import pytest

from mantagrid.errors import InfeasiblePlanError, PlanningError, PlanRequestError
from mantagrid.layout import Layout
from mantagrid.planning import Plan, PlannerLimits, PlanTask, SeparationPolicy, plan
from mantagrid.planning.problem import build_problem
from mantagrid.planning.validate import plan_violations

# ----------------------------------------------------------------------------- checker


def _too_close(kind: str, a: tuple[int, int], b: tuple[int, int]) -> bool:
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    if kind == "same-module":
        return False
    if kind == "edge-adjacent":
        return dr + dc == 1
    return max(dr, dc) == 1


def _binds(policy: SeparationPolicy, active_a: bool, active_b: bool) -> bool:
    if policy.separate_passive:
        return active_a or active_b
    return active_a and active_b


def assert_valid_plan(
    layout: Layout, tasks: Sequence[PlanTask], policy: SeparationPolicy, result: Plan
) -> None:
    """Every rule, step by step and pair by pair, on module coordinates."""
    rows, cols = layout.rows, layout.cols
    paths = result.paths
    steps = result.makespan + 1
    assert list(paths) == [t.name for t in tasks]
    by_name = {t.name: t for t in tasks}
    for task in tasks:
        seq = paths[task.name]
        assert len(seq) == steps, f"{task.name} is not padded to the makespan"
        assert seq[0] == task.start and seq[-1] == task.target
        if task.parked:
            assert set(seq) == {task.start}
        for a, b in itertools.pairwise(seq):
            assert 0 <= b < rows * cols
            (r0, c0), (r1, c1) = divmod(a, cols), divmod(b, cols)
            assert abs(r0 - r1) + abs(c0 - c1) <= 1, f"{task.name} jumps M{a} -> M{b}"
    names = list(paths)

    def active(name: str, module: int) -> bool:
        task = by_name[name]
        return not task.parked and module != task.target

    for t in range(steps):
        for x, y in itertools.combinations(names, 2):
            a, b = paths[x][t], paths[y][t]
            assert a != b, f"{x} and {y} share M{a} at step {t}"
            if _too_close(policy.kind, divmod(a, cols), divmod(b, cols)) and _binds(
                policy, active(x, a), active(y, b)
            ):
                raise AssertionError(f"{x} (M{a}) and {y} (M{b}) too close at step {t}")
            if t + 1 < steps:
                a1, b1 = paths[x][t + 1], paths[y][t + 1]
                assert not (a1 == b and b1 == a and a != b1), f"{x} and {y} swap at {t}"
                if not policy.follow:
                    assert not (a1 == b and a1 != a), f"{x} follows {y} into M{b} at {t}"
                    assert not (b1 == a and b1 != b), f"{y} follows {x} into M{a} at {t}"
    costs = {}
    for task in tasks:
        if task.parked:
            continue
        seq = paths[task.name]
        last_away = max((t for t, m in enumerate(seq) if m != task.target), default=-1)
        costs[task.name] = last_away + 1
    assert result.costs == costs
    assert result.sum_of_costs == sum(costs.values())
    assert result.makespan == max(costs.values(), default=0)


def manhattan(layout: Layout, a: int, b: int) -> int:
    (r0, c0), (r1, c1) = layout.module_rc(a), layout.module_rc(b)
    return abs(r0 - r1) + abs(c0 - c1)


def reference_makespan(
    layout: Layout, tasks: Sequence[PlanTask], policy: SeparationPolicy
) -> int | None:
    """Optimal makespan by BFS over joint configurations, or None if no plan exists."""
    cols, n = layout.cols, layout.n_modules
    parked = [t.start for t in tasks if t.parked]
    moving = [t for t in tasks if not t.parked]
    goals = tuple(t.target for t in moving)

    def steps(c: int) -> list[int]:
        return [c, *layout.edge_neighbours(c)]

    def ok(q: tuple[int, ...], q1: tuple[int, ...]) -> bool:
        if len(set(q1)) < len(q1) or any(c in parked for c in q1):
            return False
        for i, j in itertools.permutations(range(len(q)), 2):
            if q1[i] != q[i] and q1[i] == q[j] and (not policy.follow or q1[j] == q[i]):
                return False
        act = [q1[i] != goals[i] for i in range(len(q))]
        cells = list(q1) + parked
        flags = act + [False] * len(parked)
        for i, j in itertools.combinations(range(len(cells)), 2):
            if _too_close(policy.kind, divmod(cells[i], cols), divmod(cells[j], cols)) and _binds(
                policy, flags[i], flags[j]
            ):
                return False
        return True

    start = tuple(t.start for t in moving)
    assert n < 16
    seen = {start: 0}
    queue = collections.deque([start])
    while queue:
        q = queue.popleft()
        if q == goals:
            return seen[q]
        for q1 in itertools.product(*(steps(c) for c in q)):
            if q1 not in seen and ok(q, q1):
                seen[q1] = seen[q] + 1
                queue.append(q1)
    return None


# ----------------------------------------------------------------------------- basics


def test_single_object_gets_a_manhattan_path() -> None:
    layout = Layout(4, 5)
    tasks = [PlanTask("egg", 0, 19)]
    result = plan(layout, tasks)
    assert_valid_plan(layout, tasks, SeparationPolicy(), result)
    assert result.makespan == result.sum_of_costs == 3 + 4 == result.lower_bound
    assert result.method == "prioritized"


def test_object_already_at_target_costs_nothing() -> None:
    layout = Layout(2, 2)
    tasks = [PlanTask("a", 1, 1), PlanTask.parked_at("p", 2)]
    result = plan(layout, tasks)
    assert result.paths == {"a": [1], "p": [2]}
    assert (result.makespan, result.sum_of_costs) == (0, 0)
    assert plan(layout, []).to_dict() == {
        "policy": "same-module",
        "makespan": 0,
        "sum_of_costs": 0,
        "paths": [],
    }


def test_crossing_objects_on_a_2x2_and_the_json_shape() -> None:
    layout = Layout(2, 2)
    tasks = [PlanTask("a", 0, 3), PlanTask("b", 3, 0)]
    result = plan(layout, tasks)
    assert_valid_plan(layout, tasks, SeparationPolicy(), result)
    assert (result.makespan, result.sum_of_costs) == (2, 4)
    data = result.to_dict()
    assert list(data) == ["policy", "makespan", "sum_of_costs", "paths"]
    assert data["paths"] == [
        {"object": "a", "modules": result.paths["a"]},
        {"object": "b", "modules": result.paths["b"]},
    ]


def test_parked_objects_are_obstacles_for_all_time() -> None:
    layout = Layout(3, 3)
    tasks = [PlanTask("a", 3, 5), PlanTask.parked_at("p", 4)]
    result = plan(layout, tasks)
    assert_valid_plan(layout, tasks, SeparationPolicy(), result)
    assert result.costs["a"] == 4  # around the centre
    assert result.paths["p"] == [4] * 5


def test_follow_option_lets_a_queue_move_together() -> None:
    layout = Layout(1, 4)
    tasks = [PlanTask("a", 0, 1), PlanTask("b", 1, 2), PlanTask("c", 2, 3)]
    strict = plan(layout, tasks)
    assert_valid_plan(layout, tasks, SeparationPolicy(), strict)
    assert strict.makespan == 3  # each waits for the module ahead to be empty for a step
    follow = SeparationPolicy(follow=True)
    loose = plan(layout, tasks, follow)
    assert_valid_plan(layout, tasks, follow, loose)
    assert loose.makespan == 1


def test_rotation_needs_follow_and_swaps_are_never_allowed() -> None:
    layout = Layout(2, 2)
    ring = [PlanTask("a", 0, 1), PlanTask("b", 1, 3), PlanTask("c", 3, 2), PlanTask("d", 2, 0)]
    follow = SeparationPolicy(follow=True)
    result = plan(layout, ring, follow)
    assert_valid_plan(layout, ring, follow, result)
    assert result.makespan == 1
    with pytest.raises(InfeasiblePlanError, match="no plan exists"):
        plan(layout, ring)
    swap = [PlanTask("a", 0, 1), PlanTask("b", 1, 0)]
    for policy in (SeparationPolicy(), follow):
        with pytest.raises(InfeasiblePlanError, match=r"'a', 'b'"):
            plan(Layout(1, 2), swap, policy)


@pytest.mark.parametrize("kind", ["same-module", "edge-adjacent", "diagonal"])
def test_objects_two_rows_apart_pass_freely(kind: str) -> None:
    layout = Layout(3, 5)
    tasks = [PlanTask("a", 0, 4), PlanTask("b", 14, 10)]
    policy = SeparationPolicy(kind)  # type: ignore[arg-type]
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    assert result.costs == {"a": 4, "b": 4}


def test_edge_adjacent_policy_keeps_active_objects_off_a_shared_edge() -> None:
    layout = Layout(2, 4)
    tasks = [PlanTask("a", 0, 3), PlanTask("b", 7, 4)]
    assert plan(layout, tasks).makespan == 3  # side by side along the two rows
    policy = SeparationPolicy("edge-adjacent")
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    # they must cross diagonally, never one above the other
    assert result.makespan == reference_makespan(layout, tasks, policy) == 3
    assert all(
        layout.module_rc(a)[1] != layout.module_rc(b)[1]
        for a, b in zip(result.paths["a"], result.paths["b"], strict=True)
    )
    diagonal = SeparationPolicy("diagonal")
    assert reference_makespan(layout, tasks, diagonal) is None
    with pytest.raises(InfeasiblePlanError, match=r"no plan exists.*'a', 'b'"):
        plan(layout, tasks, diagonal)


def test_active_objects_may_pass_a_passive_one_unless_separate_passive() -> None:
    layout = Layout(3, 4)
    tasks = [PlanTask("a", 8, 11), PlanTask.parked_at("p", 5)]
    policy = SeparationPolicy("edge-adjacent")
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    assert result.costs["a"] == 3  # along the bottom row, past p's edge neighbour M9
    strict = SeparationPolicy("edge-adjacent", separate_passive=True)
    with pytest.raises(PlanRequestError, match=r"'a' cannot reach.*'p'"):
        plan(layout, tasks, strict)


def test_finished_object_is_passive_and_targets_may_touch() -> None:
    layout = Layout(1, 5)
    tasks = [PlanTask("a", 0, 2), PlanTask("b", 4, 3)]
    for kind in ("edge-adjacent", "diagonal"):
        policy = SeparationPolicy(kind)  # type: ignore[arg-type]
        result = plan(layout, tasks, policy)
        assert_valid_plan(layout, tasks, policy, result)
        assert result.paths["a"][-1] == 2 and result.paths["b"][-1] == 3


def test_separate_passive_still_reaches_touching_targets_when_possible() -> None:
    layout = Layout(3, 3)
    tasks = [PlanTask("a", 0, 1), PlanTask("b", 8, 2)]
    policy = SeparationPolicy("edge-adjacent", separate_passive=True)
    expected = reference_makespan(layout, tasks, policy)
    assert expected is not None
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    assert result.makespan >= expected


def test_dense_request_falls_back_to_the_complete_search() -> None:
    layout = Layout(2, 3)
    # a full ring but one, turning a quarter: prioritized planning cannot solve it
    tasks = [
        PlanTask("a", 0, 1),
        PlanTask("b", 1, 2),
        PlanTask("c", 2, 5),
        PlanTask("d", 5, 4),
        PlanTask("e", 4, 3),
    ]
    policy = SeparationPolicy()
    result = plan(layout, tasks, policy, limits=PlannerLimits(restarts=0))
    assert_valid_plan(layout, tasks, policy, result)
    assert result.makespan >= (reference_makespan(layout, tasks, policy) or 0)


def test_search_budget_is_reported_as_such() -> None:
    layout = Layout(3, 3)
    tasks = [PlanTask(f"o{i}", i, (i + 1) % 8) for i in range(8)]
    limits = PlannerLimits(restarts=0, fallback_budget=50)
    with pytest.raises(InfeasiblePlanError, match="budget"):
        plan(layout, tasks, limits=limits)
    with pytest.raises(InfeasiblePlanError, match="fallback is disabled"):
        plan(layout, tasks, limits=PlannerLimits(restarts=0, use_fallback=False))


# ----------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("tasks", "needle"),
    [
        ([PlanTask("a", 0, 3), PlanTask("b", 1, 3)], r"'a' and 'b' both target M3"),
        ([PlanTask("a", 0, 3), PlanTask("b", 0, 2)], r"'a' and 'b' both start in M0"),
        ([PlanTask("a", 0, 9)], r"object 'a': target module 9 is outside the 3x3 grid"),
        ([PlanTask("a", -1, 2)], r"object 'a': start module -1 is outside"),
        ([PlanTask(f"o{i}", i, i) for i in range(10)], r"10 objects but the 3x3 grid"),
        (
            [PlanTask("a", 0, 4), PlanTask.parked_at("p", 4)],
            r"'a' targets M4, where parked object 'p' sits",
        ),
        ([PlanTask("a", 0, 1), PlanTask("a", 2, 3)], r"unique: 'a'"),
        (
            [PlanTask("a", 3, 5), *(PlanTask.parked_at(f"p{m}", m) for m in (0, 4, 6))],
            r"'a' cannot reach its target M5 from M3: parked objects 'p0', 'p4', 'p6' wall",
        ),
    ],
)
def test_ill_posed_requests_name_the_objects(tasks: list[PlanTask], needle: str) -> None:
    with pytest.raises(PlanRequestError, match=needle):
        plan(Layout(3, 3), tasks)


def test_starts_breaking_the_policy_are_refused_with_the_pair() -> None:
    layout = Layout(3, 3)
    side = [PlanTask("a", 0, 8), PlanTask("b", 1, 6)]
    corner = [PlanTask("a", 0, 8), PlanTask("b", 4, 6)]
    plan(layout, side)
    with pytest.raises(PlanRequestError, match=r"'a' \(M0\) and 'b' \(M1\)"):
        plan(layout, side, "edge-adjacent")
    plan(layout, corner, "edge-adjacent")
    with pytest.raises(PlanRequestError, match=r"diagonal.*'a' \(M0\) and 'b' \(M4\)"):
        plan(layout, corner, "diagonal")
    resting = [PlanTask("a", 0, 8), PlanTask("b", 1, 1)]  # b is already home: passive
    plan(layout, resting, "diagonal")
    with pytest.raises(PlanRequestError, match=r"'a'.*'b'"):
        plan(layout, resting, SeparationPolicy("diagonal", separate_passive=True))


def test_bad_policies_and_tasks() -> None:
    with pytest.raises(PlanRequestError, match="unknown separation policy 'near'"):
        plan(Layout(2, 2), [], "near")
    with pytest.raises(PlanRequestError, match=r"parked object 'p'.*does not move"):
        PlanTask("p", 0, 1, parked=True)
    with pytest.raises(PlanRequestError, match="module id"):
        PlanTask("x", 1.5, 2)  # type: ignore[arg-type]
    with pytest.raises(PlanRequestError, match="non-empty"):
        PlanTask("", 0, 1)
    assert SeparationPolicy.parse("Diagonal") == SeparationPolicy("diagonal")
    numpy = pytest.importorskip("numpy")
    task = PlanTask("n", numpy.int64(3), numpy.int32(0))  # type: ignore[arg-type]
    assert (type(task.start), task.start, task.target) == (int, 3, 0)


def test_infeasible_corridor_names_both_objects() -> None:
    with pytest.raises(InfeasiblePlanError, match=r"no plan exists.*'a', 'b'"):
        plan(Layout(1, 3), [PlanTask("a", 0, 2), PlanTask("b", 2, 0)])


def test_the_internal_validator_flags_a_swap() -> None:
    problem = build_problem(Layout(1, 2), [PlanTask("a", 0, 1), PlanTask("b", 1, 0)])
    assert any("swap" in v for v in plan_violations(problem, {"a": [0, 1], "b": [1, 0]}))
    assert isinstance(InfeasiblePlanError("x"), PlanningError)


# ----------------------------------------------------------------------------- brute force


TINY = [
    (Layout(2, 2), [PlanTask("a", 0, 3), PlanTask("b", 1, 2), PlanTask("c", 3, 0)]),
    (Layout(2, 3), [PlanTask("a", 0, 5), PlanTask("b", 5, 0), PlanTask("c", 2, 3)]),
    (Layout(3, 3), [PlanTask("a", 0, 8), PlanTask("b", 8, 0), PlanTask.parked_at("p", 4)]),
    (Layout(1, 4), [PlanTask("a", 0, 3), PlanTask("b", 3, 1)]),
    (Layout(2, 3), [PlanTask("a", 0, 2), PlanTask("b", 2, 0), PlanTask.parked_at("p", 4)]),
    (Layout(3, 3), [PlanTask("a", 0, 8), PlanTask("b", 2, 6)]),
    (Layout(3, 3), [PlanTask("a", 0, 2), PlanTask("b", 6, 1), PlanTask("c", 8, 0)]),
    (Layout(2, 3), [PlanTask("a", 0, 5), PlanTask("b", 2, 3)]),
    (Layout(3, 3), [PlanTask("a", 3, 5), PlanTask("b", 5, 3), PlanTask.parked_at("p", 1)]),
]


@pytest.mark.parametrize("case", range(len(TINY)))
@pytest.mark.parametrize(
    "policy",
    [
        SeparationPolicy(),
        SeparationPolicy(follow=True),
        SeparationPolicy("edge-adjacent"),
        SeparationPolicy("diagonal"),
        SeparationPolicy("edge-adjacent", separate_passive=True),
    ],
    ids=lambda p: p.describe(),
)
def test_plan_found_exactly_when_one_exists(case: int, policy: SeparationPolicy) -> None:
    layout, tasks = TINY[case]
    try:
        build_problem(layout, tasks, policy)
    except PlanRequestError:
        return
    expected = reference_makespan(layout, tasks, policy)
    if expected is None:
        with pytest.raises(InfeasiblePlanError, match="no plan exists"):
            plan(layout, tasks, policy)
        return
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    assert result.makespan >= expected


# ----------------------------------------------------------------------------- determinism


def _request() -> list[PlanTask]:
    rng = random.Random(3)
    starts = rng.sample(range(100), 30)
    targets = rng.sample(range(100), 30)
    return [
        PlanTask(f"obj-{i}", s, g) for i, (s, g) in enumerate(zip(starts, targets, strict=True))
    ]


def test_same_request_same_plan() -> None:
    layout = Layout(10, 10)
    tasks = _request()
    first = plan(layout, tasks)
    for _ in range(2):
        again = plan(layout, list(tasks))
        assert again.paths == first.paths and again.method == first.method
    dense = TINY[1][1]
    fallback = [plan(Layout(2, 3), dense, limits=PlannerLimits(restarts=0)) for _ in range(2)]
    assert fallback[0].paths == fallback[1].paths


_SCRIPT = """
import json, random
from mantagrid.layout import Layout
from mantagrid.planning import PlanTask, PlannerLimits, plan
rng = random.Random(3)
s, g = rng.sample(range(100), 30), rng.sample(range(100), 30)
tasks = [PlanTask(f"obj-{i}", a, b) for i, (a, b) in enumerate(zip(s, g))]
ring = [PlanTask("a", 0, 1), PlanTask("b", 1, 2), PlanTask("c", 2, 5), PlanTask("d", 5, 4)]
out = [plan(Layout(10, 10), tasks).to_dict(), plan(Layout(2, 3), ring,
       limits=PlannerLimits(restarts=0)).to_dict()]
print(json.dumps(out))
"""


def test_plans_do_not_depend_on_hash_seeds() -> None:
    outputs = []
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        done = subprocess.run(
            [sys.executable, "-c", _SCRIPT],
            capture_output=True,
            text=True,
            env=env,
            timeout=120,
            check=True,
        )
        outputs.append(done.stdout)
    assert outputs[0] == outputs[1]

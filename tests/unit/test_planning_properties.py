"""Property tests of the planner on random requests (hypothesis).

Every plan is checked with the independent checker of ``test_planning.py``
(:func:`assert_valid_plan`, written from the rules, not from the planner's bookkeeping) and,
for tiny requests, against an exhaustive search (:func:`reference_makespan`).
"""

from __future__ import annotations

import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_planning import assert_valid_plan, manhattan, reference_makespan

from mantagrid.errors import InfeasiblePlanError, PlanRequestError
from mantagrid.layout import Layout
from mantagrid.planning import PlannerLimits, PlanTask, SeparationPolicy, plan
from mantagrid.planning.problem import build_problem

policies = st.builds(
    SeparationPolicy,
    kind=st.sampled_from(["same-module", "edge-adjacent", "diagonal"]),
    follow=st.booleans(),
    separate_passive=st.booleans(),
)
common = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)


def separated_starts(
    layout: Layout, count: int, policy: SeparationPolicy, rng: random.Random
) -> list[int]:
    """Up to ``count`` random modules, none in another's separation zone."""
    cells = list(range(layout.n_modules))
    rng.shuffle(cells)
    chosen: list[int] = []
    banned: set[int] = set()
    for cell in cells:
        if len(chosen) == count:
            break
        if cell in banned:
            continue
        chosen.append(cell)
        r, c = layout.module_rc(cell)
        banned.add(cell)
        for dr, dc in policy.zone_offsets:
            if 0 <= r + dr < layout.rows and 0 <= c + dc < layout.cols:
                banned.add(layout.module_id(r + dr, c + dc))
    return chosen


def random_tasks(
    layout: Layout, count: int, parked: int, policy: SeparationPolicy, rng: random.Random
) -> list[PlanTask]:
    starts = separated_starts(layout, count, policy, rng)
    targets = rng.sample(range(layout.n_modules), len(starts))
    tasks = [PlanTask(f"o{i}", s, g) for i, (s, g) in enumerate(zip(starts, targets, strict=True))]
    free = [m for m in range(layout.n_modules) if m not in set(starts) | set(targets)]
    tasks += [
        PlanTask.parked_at(f"p{i}", m)
        for i, m in enumerate(rng.sample(free, min(parked, len(free))))
    ]
    return tasks


@settings(common, max_examples=25)
@given(
    rows=st.integers(4, 32),
    cols=st.integers(4, 32),
    kind=st.sampled_from(["same-module", "edge-adjacent", "diagonal"]),
    follow=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
)
def test_sparse_requests_are_always_planned(
    rows: int, cols: int, kind: str, follow: bool, seed: int
) -> None:
    layout = Layout(rows, cols)
    policy = SeparationPolicy(kind, follow=follow)  # type: ignore[arg-type]
    rng = random.Random(seed)
    count = min(64, max(1, layout.n_modules // 12))
    tasks = random_tasks(layout, count, 0, policy, rng)
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    distances = [manhattan(layout, t.start, t.target) for t in tasks]
    assert result.sum_of_costs >= sum(distances) == result.lower_bound
    assert result.makespan >= max(distances)
    assert all(result.costs[t.name] >= d for t, d in zip(tasks, distances, strict=True))


@settings(common, max_examples=30)
@given(
    rows=st.integers(1, 32),
    cols=st.integers(1, 32),
    policy=policies,
    count=st.integers(1, 64),
    occupancy=st.floats(0.0, 0.3),
    seed=st.integers(0, 2**32 - 1),
)
def test_any_request_gives_a_valid_plan_or_a_clear_error(
    rows: int,
    cols: int,
    policy: SeparationPolicy,
    count: int,
    occupancy: float,
    seed: int,
) -> None:
    layout = Layout(rows, cols)
    rng = random.Random(seed)
    count = min(count, layout.n_modules)
    parked = int(occupancy * layout.n_modules)
    tasks = random_tasks(layout, count, parked, policy, rng)
    limits = PlannerLimits(restarts=2, fallback_budget=20_000)
    try:
        result = plan(layout, tasks, policy, limits=limits)
    except PlanRequestError as err:
        # the only refusals these requests can earn: walled off, or parked objects too close
        # to a start (with separate_passive)
        assert "cannot reach" in str(err) or "forbids from step 0" in str(err)
        return
    except InfeasiblePlanError as err:
        assert any(f"'{t.name}'" in str(err) for t in tasks)
        return
    assert_valid_plan(layout, tasks, policy, result)


@settings(common, max_examples=30)
@given(
    rows=st.integers(1, 32),
    cols=st.integers(1, 32),
    policy=policies,
    seed=st.integers(0, 2**32 - 1),
)
def test_objects_on_separate_rows_take_manhattan_paths(
    rows: int, cols: int, policy: SeparationPolicy, seed: int
) -> None:
    layout = Layout(rows, cols)
    rng = random.Random(seed)
    tasks = [
        PlanTask(
            f"row{r}",
            layout.module_id(r, rng.randrange(cols)),
            layout.module_id(r, rng.randrange(cols)),
        )
        for r in range(0, rows, 2)
    ][:64]
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    for task in tasks:
        assert result.costs[task.name] == manhattan(layout, task.start, task.target)
    assert result.sum_of_costs == result.lower_bound


@settings(common, max_examples=40)
@given(
    rows=st.integers(1, 32),
    cols=st.integers(1, 32),
    policy=policies,
    data=st.data(),
)
def test_a_single_object_takes_a_shortest_path(
    rows: int, cols: int, policy: SeparationPolicy, data: st.DataObject
) -> None:
    layout = Layout(rows, cols)
    start = data.draw(st.integers(0, layout.n_modules - 1))
    target = data.draw(st.integers(0, layout.n_modules - 1))
    tasks = [PlanTask("solo", start, target)]
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    assert result.makespan == result.sum_of_costs == manhattan(layout, start, target)


@settings(common, max_examples=60)
@given(
    rows=st.integers(1, 3),
    cols=st.integers(1, 3),
    policy=policies,
    count=st.integers(1, 3),
    parked=st.integers(0, 2),
    seed=st.integers(0, 2**32 - 1),
)
def test_tiny_requests_match_an_exhaustive_search(
    rows: int, cols: int, policy: SeparationPolicy, count: int, parked: int, seed: int
) -> None:
    layout = Layout(rows, cols)
    rng = random.Random(seed)
    n = layout.n_modules
    count = min(count, n)
    starts = rng.sample(range(n), count)
    targets = rng.sample(range(n), count)
    tasks = [PlanTask(f"o{i}", s, g) for i, (s, g) in enumerate(zip(starts, targets, strict=True))]
    free = [m for m in range(n) if m not in set(starts) | set(targets)]
    tasks += [PlanTask.parked_at(f"p{i}", m) for i, m in enumerate(free[:parked])]
    try:
        build_problem(layout, tasks, policy)
    except PlanRequestError:
        return
    expected = reference_makespan(layout, tasks, policy)
    if expected is None:
        try:
            plan(layout, tasks, policy)
        except InfeasiblePlanError as err:
            assert "no plan exists" in str(err)
        else:
            raise AssertionError("planned a request that has no plan")
        return
    result = plan(layout, tasks, policy)
    assert_valid_plan(layout, tasks, policy, result)
    assert result.makespan >= expected

"""Speed and quality of the multi-object module planner (``mantagrid.planning.plan``).

For 8x8 with 16 moving objects, 16x16 with 32 and 32x32 with 64, at 30% module occupancy
(parked objects are added at random free modules until moving + parked objects fill 30% of
the modules), under each separation policy, prints the planning time (best of ``--repeats``
runs per request, ``time.perf_counter``, one core), the ratio of the sum of costs to the
sum of Manhattan distances (1.00 = every object on a Manhattan path without waiting), and
to the sum of shortest paths around the parked objects (``SoC/BFS``: what remains is
waiting and detours for other moving objects), over
``--requests`` seeded random requests per case. Also the headline case: 32x32 with 64
objects and nothing parked. Usage::

    python benchmarks/planner.py [--repeats 5] [--requests 5] [--seed 0]

Requests: starts are drawn one by one at random, skipping modules that would break the
policy against an earlier start (the planner refuses such starts); targets are distinct
random modules; parked modules are drawn from the modules that are neither a start nor a
target. A request that parked objects wall off, or whose starts do not fit, is redrawn (the
printout counts redraws; a case is skipped after 200). "failed" counts requests the planner
gave up on (InfeasiblePlanError); their time is the time to give up.
"""

from __future__ import annotations

import argparse
import random
import statistics
import time
from collections import deque

from mantagrid.errors import InfeasiblePlanError, PlanRequestError
from mantagrid.layout import Layout
from mantagrid.planning import POLICY_KINDS, PlanTask, SeparationPolicy, build_problem, plan


class _NoRoom(Exception):
    """The random draw could not place enough separated starts."""


def random_request(
    layout: Layout, moving: int, parked: int, policy: SeparationPolicy, rng: random.Random
) -> list[PlanTask]:
    """A random request whose starts respect ``policy`` (see the module docstring)."""
    n = layout.n_modules
    cols = layout.cols
    offsets = policy.zone_offsets
    order = list(range(n))
    rng.shuffle(order)
    starts: list[int] = []
    banned: set[int] = set()
    for cell in order:
        if len(starts) == moving:
            break
        if cell in banned:
            continue
        starts.append(cell)
        banned.add(cell)
        r, c = divmod(cell, cols)
        for dr, dc in offsets:
            if 0 <= r + dr < layout.rows and 0 <= c + dc < cols:
                banned.add((r + dr) * cols + c + dc)
    if len(starts) < moving:
        raise _NoRoom(f"cannot draw {moving} starts that respect {policy.kind} on {layout.grid}")
    targets = rng.sample(range(n), moving)
    free = [c for c in range(n) if c not in set(starts) | set(targets)]
    parked_cells = rng.sample(free, parked)
    tasks = [PlanTask(f"o{i}", s, g) for i, (s, g) in enumerate(zip(starts, targets, strict=True))]
    tasks += [PlanTask.parked_at(f"p{i}", c) for i, c in enumerate(parked_cells)]
    return tasks


def shortest_paths(layout: Layout, tasks: list[PlanTask]) -> int:
    """Sum over moving objects of the BFS distance around parked modules (one at a time)."""
    parked = {t.start for t in tasks if t.parked}
    total = 0
    for task in tasks:
        if task.parked:
            continue
        dist = {task.start: 0}
        queue = deque([task.start])
        while queue and task.target not in dist:
            c = queue.popleft()
            for v in layout.edge_neighbours(c):
                if v not in dist and v not in parked:
                    dist[v] = dist[c] + 1
                    queue.append(v)
        total += dist[task.target]
    return total


def bench_case(
    grid: str, moving: int, occupancy: float, kind: str, args: argparse.Namespace
) -> dict[str, object]:
    layout = Layout.from_grid(grid)
    policy = SeparationPolicy.parse(kind)
    parked = max(0, round(occupancy * layout.n_modules) - moving)
    rng = random.Random(f"{args.seed}-{grid}-{moving}-{kind}-{occupancy}")
    times: list[float] = []
    ratios: list[float] = []
    detour: list[float] = []
    methods: dict[str, int] = {}
    redraws = 0
    for _ in range(args.requests):
        for _attempt in range(200):
            try:
                tasks = random_request(layout, moving, parked, policy, rng)
                build_problem(layout, tasks, policy)
                break
            except (PlanRequestError, _NoRoom):
                redraws += 1
        else:
            return {"grid": grid, "moving": moving, "parked": parked, "policy": kind, "skip": True}
        best = float("inf")
        outcome = ""
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            try:
                result = plan(layout, tasks, policy)
                outcome = "restarted" if "restart" in result.method else result.method
            except InfeasiblePlanError:
                outcome = "failed"
            best = min(best, time.perf_counter() - t0)
        times.append(best)
        if outcome != "failed":
            ratios.append(result.sum_of_costs / max(1, result.lower_bound))
            detour.append(result.sum_of_costs / max(1, shortest_paths(layout, tasks)))
        methods[outcome] = methods.get(outcome, 0) + 1
    return {
        "grid": grid,
        "moving": moving,
        "parked": parked,
        "policy": kind,
        "median_ms": 1000 * statistics.median(times),
        "max_ms": 1000 * max(times),
        "ratio": statistics.mean(ratios) if ratios else float("nan"),
        "ratio_max": max(ratios) if ratios else float("nan"),
        "detour": statistics.mean(detour) if detour else float("nan"),
        "methods": ", ".join(f"{k} {v}" for k, v in sorted(methods.items())),
        "redraws": redraws,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per request (best kept)")
    parser.add_argument("--requests", type=int, default=5, help="random requests per case")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    cases = [("8x8", 16, 0.3), ("16x16", 32, 0.3), ("32x32", 64, 0.3), ("32x32", 64, 0.0)]
    print(
        f"planner benchmark: best of {args.repeats} runs per request, {args.requests} seeded "
        f"requests per case (seed {args.seed}); occupancy 30% = moving objects plus parked "
        "objects at random free modules; starts drawn to respect the policy"
    )
    header = (
        f"{'grid':>6} {'moving':>6} {'parked':>6} {'policy':>13} {'median ms':>9} "
        f"{'max ms':>7} {'SoC/Manh':>8} {'worst':>6} {'SoC/BFS':>7}  method (redraws)"
    )
    print(header)
    for grid, moving, occupancy in cases:
        for kind in POLICY_KINDS:
            row = bench_case(grid, moving, occupancy, kind, args)
            if row.get("skip"):
                print(
                    f"{row['grid']:>6} {row['moving']:>6} {row['parked']:>6} {row['policy']:>13} "
                    f"   (skipped: {moving} starts that respect the policy do not fit by "
                    "random draws)"
                )
                continue
            print(
                f"{row['grid']:>6} {row['moving']:>6} {row['parked']:>6} {row['policy']:>13} "
                f"{row['median_ms']:>9.1f} {row['max_ms']:>7.1f} {row['ratio']:>8.3f} "
                f"{row['ratio_max']:>6.3f} {row['detour']:>7.3f}  {row['methods']} "
                f"({row['redraws']})",
                flush=True,
            )


if __name__ == "__main__":
    main()

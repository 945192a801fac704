"""Many objects at once on a large grid, against the same objects one after another.

For each case (default: 16x16 with 64 objects on the surface backend), draws the objects from
a seed: catalogue objects with unique names, each starting anywhere inside its own module
(clear of the edges by its footprint + 2 cm) with a target at least 5 cm inside another
module, no two objects sharing a start or a target module. Then:

- **parallel**: every object at once with the parallel executor (``run_parallel``: the
  conflict-free plan, the ``same-module`` policy, ``level`` compensation of resting objects);
- **one after another**: each object alone on the same grid, a closed-loop reach from its
  start to its target; their simulated times summed (the paper's argument for parallel
  manipulation is this ratio).

It prints objects delivered within 0.03 m, the plan's makespan (steps of the plan), the
simulated time of each way, the speed-up (one after another / parallel, simulated time) and
the wall times, and the parallel run's outcomes. Usage::

    python benchmarks/many_objects.py [--cases 16x16:64,8x8:16,6x6:8,4x4:4] [--seed 0]
        [--backend surface|fabric] [--handover-blend S] [--timeout-excludes-waiting]
        [--suite-timeouts]

``--handover-blend S`` runs both ways with the bumpless hand-over
(``closed_loop.handover_blend_s``, off in the shipped tuning; ``docs/results/handover/``).
``--suite-timeouts`` gives every object the reach suite's time limit, 40 s + 15 s per module
hop of its shortest route (``ObjectTask.timeout_s``; both ways), instead of the config's
90 s for every route (a 16x16 route has up to 30 hops).
``--timeout-excludes-waiting`` runs them with ``timeout_counts_waiting: False``: an
object's waits for the others (the plan's step barrier, a pass sharing its actuators) do
not count towards its timeout (a lone object never waits, so only the parallel run
changes).
"""

from __future__ import annotations

import argparse
import os
import time
from collections import Counter
from dataclasses import dataclass, replace

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from mantagrid.experiments.reach_suite.experiment import TIMEOUT_BASE_S, TIMEOUT_PER_HOP_S
from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE, resolve_object, with_name
from mantagrid.platform.registry import create_platform
from mantagrid.runtime.parallel import ObjectTask, run_parallel
from mantagrid.runtime.reach import ReachTask, run_reach
from mantagrid.runtime.tuning import platform_reach_config

THRESHOLD_M = 0.03
START_CLEARANCE_M = 0.02
TARGET_INSET_M = 0.05


@dataclass(frozen=True)
class Case:
    grid: str
    objects: int


def parse_cases(text: str) -> list[Case]:
    cases = []
    for part in text.split(","):
        grid, _, count = part.strip().partition(":")
        layout = Layout.from_grid(grid)
        n = int(count)
        if not 1 <= n <= layout.n_modules // 2:
            raise SystemExit(f"{part}: give 1 to {layout.n_modules // 2} objects on {grid}")
        cases.append(Case(grid, n))
    return cases


def _point_in(
    rng: np.random.Generator, layout: Layout, module: int, inset: float
) -> tuple[float, float]:
    cx, cy = layout.module_center(module)
    half = layout.pitch_m / 2 - inset
    return (cx + float(rng.uniform(-half, half)), cy + float(rng.uniform(-half, half)))


def draw(case: Case, seed: int) -> list[ObjectTask]:
    """The case's objects: distinct start modules, distinct target modules (none of them a
    start module), starts and targets anywhere inside their modules."""
    layout = Layout.from_grid(case.grid)
    rng = np.random.default_rng(np.random.SeedSequence([seed, layout.n_modules, case.objects]))
    modules = rng.permutation(layout.n_modules)
    starts, targets = modules[: case.objects], modules[case.objects : 2 * case.objects]
    names = sorted(CATALOGUE)
    tasks = []
    for i, (s, t) in enumerate(zip(starts, targets, strict=True)):
        spec = with_name(resolve_object(str(rng.choice(names))), f"o{i}")
        start = _point_in(rng, layout, int(s), spec.footprint_radius_m + START_CLEARANCE_M)
        tasks.append(ObjectTask(spec, start, _point_in(rng, layout, int(t), TARGET_INSET_M)))
    return tasks


def with_suite_timeouts(layout: Layout, tasks: list[ObjectTask]) -> list[ObjectTask]:
    """The tasks with the reach suite's time limit each: 40 s + 15 s per module hop."""
    out = []
    for task in tasks:
        start, target = layout.module_of(*task.start), layout.module_of(*task.target)
        (r0, c0), (r1, c1) = layout.module_rc(start), layout.module_rc(target)
        hops = abs(r1 - r0) + abs(c1 - c0)
        out.append(replace(task, timeout_s=TIMEOUT_BASE_S + TIMEOUT_PER_HOP_S * hops))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--cases", default="16x16:64,8x8:16,6x6:8,4x4:4")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--backend", default="surface", choices=("surface", "fabric"))
    parser.add_argument(
        "--handover-blend", type=float, default=None, help="bumpless hand-over, seconds"
    )
    parser.add_argument(
        "--timeout-excludes-waiting",
        action="store_true",
        help="an object's waits for the others do not count towards its timeout",
    )
    parser.add_argument(
        "--suite-timeouts",
        action="store_true",
        help="each object's time limit the reach suite's: 40 s + 15 s per module hop",
    )
    args = parser.parse_args()
    blend = "" if args.handover_blend is None else f", hand-over blend {args.handover_blend:g} s"
    if args.timeout_excludes_waiting:
        blend += ", waits not counted towards the timeout"
    if args.suite_timeouts:
        blend += ", time limits 40 s + 15 s per hop"
    print(
        f"backend {args.backend}, seed {args.seed}{blend}; delivered = within {THRESHOLD_M} m "
        "at the end; speed-up = one after another / parallel, in simulated time"
    )
    print(
        f"{'case':>9} {'delivered':>10} {'makespan':>9} {'parallel s':>11} {'serial s':>9} "
        f"{'speed-up':>9} {'serial ok':>10} {'wall par s':>11} {'wall ser s':>11}"
    )
    for case in parse_cases(args.cases):
        layout = Layout.from_grid(case.grid)
        tasks = draw(case, args.seed)
        if args.suite_timeouts:
            tasks = with_suite_timeouts(layout, tasks)
        with create_platform(args.backend, layout) as platform:
            extra: dict[str, object] = (
                {}
                if args.handover_blend is None
                else {"closed_loop": {"handover_blend_s": args.handover_blend}}
            )
            if args.timeout_excludes_waiting:
                extra["timeout_counts_waiting"] = False
            config = platform_reach_config(platform, mode="closed-loop", **extra)
            t0 = time.perf_counter()
            result = run_parallel(platform, tasks, config, seed=args.seed)
            wall_parallel = time.perf_counter() - t0
            delivered = sum(
                r.final_error_m is not None and r.final_error_m <= THRESHOLD_M
                for r in result.results.values()
            )
            serial_s, serial_ok = 0.0, 0
            t0 = time.perf_counter()
            for task in tasks:
                alone = run_reach(
                    platform,
                    ReachTask(task.obj, task.start, task.target),
                    task.reach_config(config),
                    seed=args.seed,
                )
                serial_s += alone.time_s
                serial_ok += alone.success
            wall_serial = time.perf_counter() - t0
        print(
            f"{case.grid + ':' + str(case.objects):>9} {delivered:>4} / {case.objects:<3} "
            f"{result.makespan:>9} {result.time_s:>11.1f} {serial_s:>9.1f} "
            f"{serial_s / max(result.time_s, 1e-9):>8.1f}x {serial_ok:>4} / {case.objects:<3} "
            f"{wall_parallel:>11.1f} {wall_serial:>11.1f}",
            flush=True,
        )
        outcomes = Counter(r.outcome for r in result.results.values())
        print(
            f"{'':>9} parallel outcomes: "
            + ", ".join(f"{k} {v}" for k, v in outcomes.most_common())
        )


if __name__ == "__main__":
    main()

"""The decisions of the manipulation claims (passing, directional, target reaching,
multi-object): pure functions of an experiment's result rows.

Each returns a :class:`Judgement`: ``holds``, ``does not hold`` or ``not measured`` (the
rows it needs are missing: never ``holds``), with our value as text. Rows are the ones
the experiments store under ``<out>/rows/`` (see their ``run_trial``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mantagrid.experiments.passing.metrics import positional_deviation
from mantagrid.experiments.tables import fmt, mean

Verdict = Literal["holds", "does not hold", "not measured"]
HOLDS: Verdict = "holds"
FAILS: Verdict = "does not hold"
NOT_MEASURED: Verdict = "not measured"

Rows = Sequence[Mapping[str, Any]]

DISTINGUISHABLE_M = 0.05
"""Two square sides are distinguishable when they differ by at least this (a tenth of the
0.5 m module): the paper's "clearly distinguishable paths" given a number."""
CENTRAL_TOLERANCE_M = 0.05
"""A square is the central (normal) one when its side is this close to the module pitch."""
DIRECTIONS = ("center", "left", "right")


@dataclass(frozen=True)
class Judgement:
    """A claim decided on our rows: the verdict and our value in words."""

    verdict: Verdict
    ours: str


def not_measured(why: str) -> Judgement:
    return Judgement(NOT_MEASURED, why)


def verdict(holds: bool) -> Verdict:
    return HOLDS if holds else FAILS


def plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def metres(value: float | None) -> str:
    return "—" if value is None else f"{value:.3f} m"


def _where(rows: Rows, **match: Any) -> list[Mapping[str, Any]]:
    return [r for r in rows if all(r.get(k) == v for k, v in match.items())]


def passing_deviation(rows: Rows, *, obj: str, mode: str, limit_m: float) -> Judgement:
    """Passing M0 → M2 → M0 of ``obj`` in ``mode`` on 2x2: holds when every trial reached
    both legs and the mean positional deviation (the passing experiment's) is within
    ``limit_m``. Needs two trials (a deviation from the mean path needs two paths)."""
    group = _where(rows, object=obj, mode=mode, grid="2x2")
    if len(group) < 2:
        trials = plural(len(group), "trial")
        return not_measured(f"{trials} of the {obj} in {mode}; the deviation needs two")
    reached = [r for r in group if r.get("success")]
    deviations = [
        positional_deviation([np.array(r["legs"][leg], dtype=float) for r in reached])
        for leg in (0, 1)
    ]
    deviation = mean(deviations)
    ours = (
        f"{len(reached)} of {len(group)} trials with both legs reached; "
        f"mean positional deviation {metres(deviation)}"
    )
    holds = len(reached) == len(group) and deviation is not None and deviation <= limit_m
    return Judgement(verdict(holds), ours)


def _sides(group: Mapping[str, Mapping[str, Any]]) -> str:
    parts = []
    for d in DIRECTIONS:
        row = group[d]
        side = row.get("square_side_m")
        if not row.get("success"):
            crossings = plural(int(row.get("crossings", 0)), "crossing")
            parts.append(f"{d} {row.get('outcome', 'failed')} after {crossings}")
        else:
            parts.append(f"{d} {metres(side)}")
    return "square side " + ", ".join(parts)


def _directional_group(rows: Rows, obj: str, mode: str) -> dict[str, Mapping[str, Any]] | Judgement:
    group = {str(r["direction"]): r for r in _where(rows, object=obj, mode=mode)}
    missing = [d for d in DIRECTIONS if d not in group]
    if missing:
        return not_measured(f"no {obj} trial for {', '.join(missing)}")
    return group


def three_squares(rows: Rows, *, obj: str, mode: str) -> Judgement:
    """Directional passing of ``obj``: the three squares are completed and distinguishable
    (left smaller than center smaller than right, by :data:`DISTINGUISHABLE_M` each)."""
    group = _directional_group(rows, obj, mode)
    if isinstance(group, Judgement):
        return group
    sides = [group[d].get("square_side_m") for d in DIRECTIONS]
    complete = all(group[d].get("success") for d in DIRECTIONS) and None not in sides
    center, left, right = (float(s) if s is not None else 0.0 for s in sides)
    ordered = left + DISTINGUISHABLE_M <= center and center + DISTINGUISHABLE_M <= right
    return Judgement(verdict(complete and ordered), _sides(group))


def mostly_central(rows: Rows, *, obj: str, mode: str, normal_side_m: float) -> Judgement:
    """Directional passing of ``obj``: every direction completes its square and at least
    two of the three (the center one among them) are the central square (side within
    :data:`CENTRAL_TOLERANCE_M` of ``normal_side_m``), whichever actuator was raised."""
    group = _directional_group(rows, obj, mode)
    if isinstance(group, Judgement):
        return group

    def central(d: str) -> bool:
        side = group[d].get("square_side_m")
        return (
            bool(group[d].get("success"))
            and side is not None
            and abs(float(side) - normal_side_m) <= CENTRAL_TOLERANCE_M
        )

    complete = all(group[d].get("success") for d in DIRECTIONS)
    count = sum(central(d) for d in DIRECTIONS)
    holds = complete and central("center") and count >= 2
    return Judgement(verdict(holds), f"{_sides(group)}; {count} of 3 central")


def target_reaching(
    rows: Rows,
    *,
    objects: Sequence[str],
    mode: str,
    threshold_m: float,
    mean_max_m: float,
    grid: str = "2x2",
) -> Judgement:
    """Target reaching on ``grid`` in ``mode``: every one of ``objects`` reached within
    ``threshold_m`` and the mean final error is under ``mean_max_m``."""
    by_object = {str(r["object"]): r for r in _where(rows, grid=grid, mode=mode)}
    missing = [o for o in objects if o not in by_object]
    if missing:
        return not_measured(f"no {grid} {mode} trial of {', '.join(missing)}")
    group = [by_object[o] for o in objects]
    reached = [
        r
        for r in group
        if r.get("success")
        and r.get("final_error_m") is not None
        and float(r["final_error_m"]) <= threshold_m
    ]
    errors = [float(r["final_error_m"]) for r in reached]
    error = sum(errors) / len(errors) if errors else None
    failed = [f"{r['object']} ({r.get('outcome')})" for r in group if r not in reached]
    ours = f"{len(reached)} / {len(group)} within {threshold_m} m, mean error {metres(error)}"
    if failed:
        ours += "; not reached: " + ", ".join(failed)
    holds = len(reached) == len(group) and error is not None and error < mean_max_m
    return Judgement(verdict(holds), ours)


def every_object_reached(rows: Rows, *, case: str, threshold_m: float) -> Judgement:
    """A multi-object case: in every run (seed) every object reached within
    ``threshold_m``."""
    runs = sorted(_where(rows, case=case), key=lambda r: int(r.get("seed", 0)))
    if not runs:
        return not_measured(f"no run of the case {case}")
    good = 0
    notes = []
    for run in runs:
        objects = run.get("per_object", [])
        ok = [
            o
            for o in objects
            if o.get("success")
            and o.get("final_error_m") is not None
            and float(o["final_error_m"]) <= threshold_m
        ]
        errors = ", ".join(
            f"{o['object']} {fmt(o.get('final_error_m'))} m"
            + ("" if o in ok else f" ({o.get('outcome', 'not reached')})")
            for o in objects
        )
        notes.append(f"seed {run.get('seed', 0)}: {errors}")
        good += bool(objects) and len(ok) == len(objects)
    ours = (
        f"{good} of {len(runs)} runs with every object within {threshold_m} m ({'; '.join(notes)})"
    )
    return Judgement(verdict(good == len(runs)), ours)

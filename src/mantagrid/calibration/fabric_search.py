"""The search behind ``mantagrid fabric calibrate``: the fit's loss and a coordinate search.

Pure: no simulation here. :func:`fit_loss` scores measured rows against the paper's,
:func:`coordinate_search` walks a grid of candidate values one parameter at a time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

METRICS = ("rmse", "d_max", "d_final")
FLOOR_M = 1e-4
"""Displacements below this count as this (a log ratio needs a positive number)."""
LOST_PENALTY = math.log(10.0) ** 2
"""The cost of one metric of an object that left the platform (a factor-10 miss)."""


@dataclass(frozen=True)
class Parameter:
    """One free parameter of the sheet (a key of ``DrapedSheet``) and the values tried."""

    name: str
    candidates: tuple[Any, ...]
    why: str = ""


def log_error(ours: float | None, paper: float) -> float:
    """(ln(ours / paper))^2, with ``ours`` floored at ``FLOOR_M``; ``LOST_PENALTY`` for None."""
    if ours is None:
        return LOST_PENALTY
    return math.log(max(ours, FLOOR_M) / paper) ** 2


def fit_loss(
    measured: Mapping[tuple[str, str], Mapping[str, Any]],
    paper: Mapping[tuple[str, str], Mapping[str, float]],
) -> float:
    """Mean squared log ratio of ours to the paper's over every fit row and metric (0 is a
    perfect fit; 0.48 is a factor of 2 on every number)."""
    terms = [
        log_error(measured[key].get(metric), float(values[metric]))
        for key, values in paper.items()
        for metric in METRICS
    ]
    return sum(terms) / len(terms)


@dataclass
class SearchResult:
    best: dict[str, Any]
    loss: float
    history: list[tuple[dict[str, Any], float]] = field(default_factory=list)
    """Every point evaluated, in order, with its loss."""


def coordinate_search(
    evaluate: Callable[[dict[str, Any]], float],
    start: Mapping[str, Any],
    space: Sequence[Parameter],
    sweeps: int = 1,
    progress: Callable[[str], None] | None = None,
) -> SearchResult:
    """Minimise ``evaluate`` over the grid of ``space``'s candidates, one parameter at a
    time from ``start`` (each point evaluated once), for ``sweeps`` passes or until a pass
    changes nothing."""
    seen: dict[tuple[tuple[str, Any], ...], float] = {}
    history: list[tuple[dict[str, Any], float]] = []

    def cost(point: dict[str, Any]) -> float:
        key = tuple(sorted(point.items()))
        if key not in seen:
            seen[key] = evaluate(dict(point))
            history.append((dict(point), seen[key]))
            if progress is not None:
                progress(f"evaluation {len(history)}: loss {seen[key]:.3f} at {point}")
        return seen[key]

    best = dict(start)
    best_loss = cost(best)
    for _ in range(sweeps):
        changed = False
        for parameter in space:
            for value in parameter.candidates:
                trial = {**best, parameter.name: value}
                loss = cost(trial)
                if loss < best_loss - 1e-12:
                    best, best_loss, changed = trial, loss, True
        if not changed:
            break
    return SearchResult(best, best_loss, history)

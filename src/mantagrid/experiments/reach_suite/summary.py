"""The reach suite's figures: success per object, per hops and per grid, time to target
(median, p95), final error, and the outcomes of the failures (pure: rows in, rows out)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

Row = Mapping[str, Any]


def _quantile(values: Sequence[float], q: float) -> float | None:
    finite = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.quantile(finite, q)) if finite else None


def _failures(group: Sequence[Row]) -> str:
    counts = Counter(str(r["outcome"]) for r in group if not r["success"])
    return ", ".join(f"{outcome} {n}" for outcome, n in counts.most_common()) or "—"


def figures(group: Sequence[Row]) -> dict[str, Any]:
    """The figures of a group of rows."""
    reached = [r for r in group if r["success"]]
    times = [float(r["time_s"]) for r in reached]
    errors = [r["final_error_m"] for r in group]
    return {
        "tasks": len(group),
        "reached": len(reached),
        "success_rate": len(reached) / len(group) if group else None,
        "median_time_s": _quantile(times, 0.5),
        "p95_time_s": _quantile(times, 0.95),
        "median_final_error_m": _quantile([e for e in errors if e is not None], 0.5),
        "failures": _failures(group),
    }


def by(rows: Sequence[Row], key: str, order: Callable[[Any], Any] = str) -> list[dict[str, Any]]:
    """:func:`figures` per value of ``key``, that column first."""
    values = sorted({r[key] for r in rows}, key=order)
    return [{key: v, **figures([r for r in rows if r[key] == v])} for v in values]


def overall(rows: Sequence[Row]) -> list[dict[str, Any]]:
    return [{"group": "all tasks", **figures(rows)}]

"""Metrics of a passive object's displacement, and their summary over repeats."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from mantagrid.experiments.interference.scenarios import (
    MEASURABLE_RMSE_M,
    SCENARIOS,
    STRATEGY_CHOICES,
    Scenario,
)
from mantagrid.experiments.tables import mean
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec


def displacement_metrics(track: np.ndarray) -> dict[str, float]:
    """RMSE_xy, d_max and d_final of an (N, 2) track against its first point."""
    d = np.hypot(track[:, 0] - track[0, 0], track[:, 1] - track[0, 1])
    return {
        "rmse": float(np.sqrt(np.mean(d**2))),
        "d_max": float(np.max(d)),
        "d_final": float(d[-1]),
    }


def _distance(layout: Layout, module: int, active: Sequence[int]) -> int:
    r, c = layout.module_rc(module)
    return min(
        max(abs(r - layout.module_rc(m)[0]), abs(c - layout.module_rc(m)[1])) for m in active
    )


def passive_summary(
    layout: Layout,
    scenario: Scenario,
    passives: Sequence[ObjectSpec],
    tracks: Sequence[Sequence[tuple[float, float]]],
) -> list[dict[str, Any]]:
    out = []
    active_modules = [t.module for t in scenario.active]
    for spec, module, track in zip(passives, scenario.passive_modules, tracks, strict=True):
        arr = np.array(track, dtype=float)
        modules = [layout.module_at(float(x), float(y)) for x, y in arr]
        off = any(m is None for m in modules)
        metrics: dict[str, float | None] = dict(displacement_metrics(arr))
        if off:
            metrics = dict.fromkeys(metrics, None)
        out.append(
            {
                "name": spec.name,
                "module": module,
                "distance": _distance(layout, module, active_modules),
                **metrics,
                "lost": any(m != module for m in modules),
                "off_platform": off,
                "track": arr[:: max(1, len(arr) // 150)].round(4).tolist(),
            }
        )
    return out


def group_rows(rows: Sequence[Mapping[str, Any]], scenario: str, obj: str, label: str) -> list[Any]:
    return [
        r
        for r in rows
        if r["scenario"] == scenario and r["object"] == obj and r["strategy"] == label
    ]


def summarise(rows: Sequence[Mapping[str, Any]], passive_index: int = 0) -> list[dict[str, Any]]:
    """Means over repeats per (scenario, object, strategy), with ΔRMSE against ``none``."""
    out = []
    keys = sorted(
        {(r["scenario"], r["object"], r["strategy"]) for r in rows},
        key=lambda k: (list(SCENARIOS).index(k[0]), k[1], strategy_order(k[2])),
    )
    for scenario, obj, label in keys:
        group = [r["passive"][passive_index] for r in group_rows(rows, scenario, obj, label)]
        base = [r["passive"][passive_index] for r in group_rows(rows, scenario, obj, "none")]
        rmse = mean([g["rmse"] for g in group])
        rmse_none = mean([g["rmse"] for g in base])
        delta = (
            None
            if rmse is None or rmse_none is None or rmse_none < MEASURABLE_RMSE_M or label == "none"
            else 100.0 * (rmse_none - rmse) / rmse_none
        )
        out.append(
            {
                "scenario": scenario,
                "object": obj,
                "strategy": label,
                "passive_module": group[0]["module"],
                "distance": group[0]["distance"],
                "n": len(group),
                "rmse": rmse,
                "rmse_sd": _sd([g["rmse"] for g in group]),
                "d_max": mean([g["d_max"] for g in group]),
                "d_final": mean([g["d_final"] for g in group]),
                "delta_rmse_pct": delta,
                "lost": f"{sum(bool(g['lost']) for g in group)}/{len(group)}",
                "off_platform": f"{sum(bool(g['off_platform']) for g in group)}/{len(group)}",
            }
        )
    return out


def strategy_order(label: str) -> int:
    return list(STRATEGY_CHOICES).index(label)


def _sd(values: Sequence[float | None]) -> float | None:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.std(finite)) if len(finite) > 1 else None

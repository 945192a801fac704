"""The validation's tables and its verdicts in words."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from mantagrid.experiments.surface_validation.cases import (
    BACKENDS,
    ERROR_AGREEMENT_M,
    PASSING_AGREEMENT_TARGET,
)
from mantagrid.experiments.tables import fmt


def pairs(rows: Sequence[Mapping[str, Any]], suite: str) -> list[tuple[Mapping[str, Any], ...]]:
    """(fabric row, surface row) per case of ``suite`` (cases with both backends only)."""
    by_case: dict[str, dict[str, Mapping[str, Any]]] = {}
    for row in rows:
        if row["suite"] == suite:
            by_case.setdefault(row["case"], {})[row["backend"]] = row
    return [
        (entry["fabric"], entry["surface"])
        for entry in by_case.values()
        if "fabric" in entry and "surface" in entry
    ]


def passing_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    return [
        {
            "mode": f["mode"],
            "pass": f"M0->M{f['dst']}",
            "object": f["object"],
            "fabric": f"{f['final_module']} ({f['outcome']})",
            "surface": f"{s['final_module']} ({s['outcome']})",
            "agree": f["final_module"] == s["final_module"],
        }
        for f, s in pairs(rows, "passing")
    ]


def reach_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for f, s in pairs(rows, "reach"):
        both = bool(f["success"] and s["success"])
        delta = abs(f["final_error_m"] - s["final_error_m"]) if both else None
        out.append(
            {
                "object": f["object"],
                "fabric": f"{f['outcome']}, {fmt(f['final_error_m'])} m, {fmt(f['time_s'])} s",
                "surface": f"{s['outcome']}, {fmt(s['final_error_m'])} m, {fmt(s['time_s'])} s",
                "both_reached": both,
                "error_difference_m": delta,
                "agree_1cm": None if delta is None else delta <= ERROR_AGREEMENT_M,
            }
        )
    return out


def interference_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for f, s in pairs(rows, "interference"):
        ratio = s["rmse"] / f["rmse"] if f["rmse"] else None
        out.append(
            {
                "scenario": f["scenario"],
                "passive": f["object"],
                "fabric_rmse_m": f["rmse"],
                "surface_rmse_m": s["rmse"],
                "ratio": ratio,
                "fabric_lost": f["lost"],
                "surface_lost": s["lost"],
            }
        )
    return out


def speed(rows: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    walls = {b: sum(r["wall_s"] for r in rows if r["backend"] == b) for b in BACKENDS}
    return {**walls, "speed_up": walls["fabric"] / walls["surface"] if walls["surface"] else 0.0}


def comparison(rows: Sequence[Mapping[str, Any]]) -> str:
    passing = passing_table(rows)
    reach = reach_table(rows)
    inter = interference_table(rows)
    lines = []
    if passing:
        agree = sum(r["agree"] for r in passing)
        rate = agree / len(passing)
        verdict = "meets" if rate >= PASSING_AGREEMENT_TARGET else "misses"
        lines.append(
            f"Passing outcomes (final module) agree in {agree} of {len(passing)} cases "
            f"({100 * rate:.0f}%; the target is 90%: {verdict} it)."
        )
        wrong = [f"{r['mode']} {r['pass']} {r['object']}" for r in passing if not r["agree"]]
        if wrong:
            lines.append("Disagreements: " + "; ".join(wrong) + ".")
    if reach:
        both = [r for r in reach if r["both_reached"]]
        close = [r for r in both if r["agree_1cm"]]
        success_agree = sum(
            1 for f, s in pairs(rows, "reach") if bool(f["success"]) == bool(s["success"])
        )
        deltas = [r["error_difference_m"] for r in both]
        lines.append(
            f"Target reaching: success agrees in {success_agree} of {len(reach)} objects; both "
            f"reached in {len(both)}, final errors within 1 cm in {len(close)} of those"
            + (f" (mean difference {100 * float(np.mean(deltas)):.1f} cm)." if deltas else ".")
        )
    if inter:
        ratios = [r["ratio"] for r in inter if r["ratio"] is not None]
        lost_agree = sum(bool(r["fabric_lost"]) == bool(r["surface_lost"]) for r in inter)
        if ratios:
            lines.append(
                f"Interference (no compensation): passive RMSE_xy surface / fabric, median "
                f"{float(np.median(ratios)):.2f} (range {min(ratios):.2f} to {max(ratios):.2f}); "
                f"'lost' agrees in {lost_agree} of {len(inter)} cases."
            )
    walls = speed(rows)
    lines.append(
        f"Wall time of the suite: fabric {walls['fabric']:.0f} s, surface {walls['surface']:.0f} s "
        f"({walls['speed_up']:.0f}x faster)."
    )
    return " ".join(lines)

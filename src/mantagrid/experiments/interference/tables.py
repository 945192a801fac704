"""The interference tables: Table II beside the paper, every strategy, beyond 2x2."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from mantagrid.experiments.interference.metrics import summarise
from mantagrid.experiments.interference.scenarios import PAPER_SCENARIOS, SCENARIOS
from mantagrid.experiments.reference import paper_reference


def _paper_rows() -> dict[tuple[str, str], dict[str, Any]]:
    ref = paper_reference()["interference"]["rows"]
    return {(r["scenario"], r["object"]): r for r in ref}


def _paper_cell(row: Mapping[str, Any] | None, part: str, metric: str) -> Any:
    if row is None:
        return None
    value = row.get(part)
    if isinstance(value, Mapping):
        return value.get(metric)
    return value  # "lost" or None


def _cell(entry: Mapping[str, Any] | None, metric: str) -> Any:
    """A metric of a summary entry; ``lost`` when every repeat left the platform."""
    if not entry:
        return None
    value = entry.get(metric)
    if value is None and str(entry.get("off_platform", "0/")).split("/")[0] not in ("", "0"):
        return "lost"
    return value


def table_two(summary: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The paper's Table II layout: one row per (scenario, object, paper strategy)."""
    paper = _paper_rows()
    by_key = {(s["scenario"], s["object"], s["strategy"]): s for s in summary}
    out = []
    for key in PAPER_SCENARIOS:
        scenario = SCENARIOS[key]
        for obj in scenario.objects:
            none = by_key.get((key, obj, "none"))
            if none is None:
                continue
            level = by_key.get((key, obj, "level"))
            ref = paper.get((scenario.paper_row or key, obj))
            for label in scenario.paper or (None,):
                comp = None if label is None else by_key.get((key, obj, label))
                if label is not None and comp is None:
                    continue
                paper_comp = _paper_cell(ref, "compensated", "rmse")
                if label == "half-mirror" and ref is not None:
                    paper_comp = ref.get("half_mirror_rmse")
                out.append(
                    {
                        "scenario": key,
                        "obj": obj,
                        "none_rmse": _cell(none, "rmse"),
                        "none_d_max": _cell(none, "d_max"),
                        "none_d_fin": _cell(none, "d_final"),
                        "none_lost": none["lost"],
                        "comp": label,
                        "comp_rmse": _cell(comp, "rmse"),
                        "comp_d_max": _cell(comp, "d_max"),
                        "comp_d_fin": _cell(comp, "d_final"),
                        "comp_lost": None if comp is None else comp["lost"],
                        "delta_rmse_pct": None if comp is None else comp["delta_rmse_pct"],
                        "level_rmse": _cell(level, "rmse"),
                        "level_d_max": _cell(level, "d_max"),
                        "level_delta_pct": None if level is None else level["delta_rmse_pct"],
                        "level_lost": None if level is None else level["lost"],
                        "paper_none_rmse": _paper_cell(ref, "none", "rmse"),
                        "paper_comp_rmse": paper_comp,
                        "paper_delta_pct": None if ref is None else ref.get("delta_rmse_pct"),
                    }
                )
    return out


TABLE_TWO_COLUMNS = [
    "scenario",
    "obj",
    "none_rmse",
    "none_d_max",
    "none_d_fin",
    "none_lost",
    "comp",
    "comp_rmse",
    "comp_d_max",
    "comp_d_fin",
    "comp_lost",
    "delta_rmse_pct",
    "level_rmse",
    "level_d_max",
    "level_delta_pct",
    "level_lost",
    "paper_none_rmse",
    "paper_comp_rmse",
    "paper_delta_pct",
]
SUMMARY_COLUMNS = [
    "scenario",
    "object",
    "strategy",
    "passive_module",
    "distance",
    "n",
    "rmse",
    "rmse_sd",
    "d_max",
    "d_final",
    "delta_rmse_pct",
    "lost",
    "off_platform",
]


def beyond_summary(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """3x3 and attenuation: one row per (scenario, strategy, passive object)."""
    out = []
    for key, scenario in SCENARIOS.items():
        if scenario.grid == "2x2":
            continue
        for index in range(len(scenario.passive_modules)):
            scoped = [r for r in rows if r["scenario"] == key]
            if scoped:
                out += summarise(scoped, index)
    return out


def display(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows for the tables: displacements to 0.1 mm (4 decimals, metres), percentages whole."""
    out = []
    for row in rows:
        shown: dict[str, Any] = {}
        for key, value in row.items():
            if isinstance(value, float) and math.isfinite(value):
                shown[key] = f"{value:.0f}" if key.endswith("_pct") else f"{value:.4f}"
            else:
                shown[key] = value
        out.append(shown)
    return out

"""The paper's interference trends, checked on our numbers (plain sentences)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from mantagrid.experiments.interference.scenarios import (
    MEASURABLE_RMSE_M,
    PAPER_SCENARIOS,
    PASSIVE_OBJECTS,
    SCENARIOS,
)
from mantagrid.experiments.tables import fmt

NEGLIGIBLE_PCT = 5.0
"""A change of RMSE_xy smaller than this (%) is reported as no change."""


def comparison(summary: Sequence[Mapping[str, Any]]) -> str:
    """The paper's trends, checked on our numbers (plain sentences)."""
    by_key = {(s["scenario"], s["object"], s["strategy"]): s for s in summary}
    lines = []
    for obj in PASSIVE_OBJECTS:
        for suffix in ("", "_far"):
            adj = by_key.get((f"target_adjacent{suffix}", obj, "none"))
            diag = by_key.get((f"target_diagonal{suffix}", obj, "none"))
            if adj and diag and adj["rmse"] is not None and diag["rmse"] is not None:
                holds = adj["rmse"] > diag["rmse"]
                lines.append(
                    f"{obj}, target{suffix}: adjacent > diagonal without compensation "
                    f"({fmt(adj['rmse'], 4)} vs {fmt(diag['rmse'], 4)} m): "
                    + ("holds" if holds else "does NOT hold")
                )
        for s in summary:
            if s["object"] != obj or s["strategy"] == "none" or s["delta_rmse_pct"] is None:
                continue
            if s["scenario"] not in PAPER_SCENARIOS:
                continue
            delta = s["delta_rmse_pct"]
            verdict = (
                "reduces"
                if delta >= NEGLIGIBLE_PCT
                else "does NOT change"
                if delta > -NEGLIGIBLE_PCT
                else "INCREASES"
            )
            lines.append(
                f"{obj}, {s['scenario']}: {s['strategy']} {verdict} RMSE_xy "
                f"(ΔRMSE {fmt(delta, 0)}%)"
            )
        for scenario in PAPER_SCENARIOS:
            level = by_key.get((scenario, obj, "level"))
            for label in SCENARIOS[scenario].paper:
                paper = by_key.get((scenario, obj, label))
                if level is None or paper is None:
                    continue
                lines.append(
                    f"{obj}, {scenario}: level {_as_good(level, paper)} {label} "
                    f"(RMSE_xy {_rmse_text(level)} vs {_rmse_text(paper)})"
                )
        for key in ("passing_opposite", "passing_opposite_h0.15"):
            opp = by_key.get((key, obj, "none"))
            if opp:
                lines.append(
                    f"{obj}, {key}: without compensation the object left its module in "
                    f"{opp['lost']} repeats, the platform in {opp['off_platform']} (paper: lost)"
                )
            half, full = (
                by_key.get((key, obj, "half-mirror")),
                by_key.get((key, obj, "full-mirror")),
            )
            if opp and half and full:
                lines.append(f"{obj}, {key}: {_between(opp, half, full)}")
    return "\n".join(lines)


def _rank(entry: Mapping[str, Any]) -> float:
    """RMSE_xy, with a lost object worse than any measured one."""
    return float("inf") if entry["rmse"] is None else float(entry["rmse"])


def _between(none: Mapping[str, Any], half: Mapping[str, Any], full: Mapping[str, Any]) -> str:
    """The paper's half-mirror lies between no compensation and full-mirror."""
    holds = _rank(full) <= _rank(half) <= _rank(none)
    return (
        f"half-mirror ({_rmse_text(half)}) between none ({_rmse_text(none)}) and full-mirror "
        f"({_rmse_text(full)}): " + ("holds" if holds else "does NOT hold")
    )


def _rmse_text(entry: Mapping[str, Any]) -> str:
    return "lost" if entry["rmse"] is None else f"{fmt(entry['rmse'], 4)} m"


def _lost_count(entry: Mapping[str, Any]) -> int:
    return int(str(entry["lost"]).split("/")[0])


def _as_good(level: Mapping[str, Any], paper: Mapping[str, Any]) -> str:
    """Whether ``level`` is at least as good as a paper strategy: it keeps the object
    whenever the paper's does, and its RMSE_xy is not larger by more than 0.1 mm."""
    if _lost_count(level) > _lost_count(paper):
        return "is WORSE than"
    if level["rmse"] is None:
        return "is as bad as" if paper["rmse"] is None else "is WORSE than"
    if paper["rmse"] is None or level["rmse"] <= paper["rmse"] + MEASURABLE_RMSE_M:
        return "is at least as good as"
    return "is WORSE than"

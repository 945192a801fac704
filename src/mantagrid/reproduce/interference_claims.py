"""The interference claims (§IV-E, Table II, the Discussion), built from the paper's
reference values; their decisions are in :mod:`mantagrid.reproduce.interference_rules`."""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial
from typing import Any

from mantagrid.experiments.interference.scenarios import SCENARIOS
from mantagrid.reproduce import interference_rules as ir
from mantagrid.reproduce.claims import Claim

PART = "interference"
SECTION_TABLE = "Interference on a neighbouring module's object (§IV-E, Table II)"
SECTION_DISCUSSION = "Interference: the Discussion (§V)"
PASSIVE = ("sphere", "puck")
STRATEGY_SCENARIO = {
    "stabilise": "target_adjacent",
    "mirror": "passing_perpendicular",
    "full-mirror": "passing_opposite",
    "half-mirror": "passing_opposite",
}
FIGURES = {
    "target_adjacent": "influence-target.png",
    "target_diagonal": "influence-target.png",
    "passing_perpendicular": "influence-passing.png",
    "passing_opposite": "influence-passing.png",
}


def _mm(value: Any) -> str:
    return "lost" if value == "lost" else f"{1000 * float(value):.0f} mm"


def _paper_rmse(cell: Any) -> Any:
    """A Table II cell as a number (RMSE_xy, m) or ``lost``."""
    return cell["rmse"] if isinstance(cell, Mapping) else cell


def _rows(ref: Mapping[str, Any]) -> dict[tuple[str, str], Mapping[str, Any]]:
    return {(r["scenario"], r["object"]): r for r in ref["interference"]["rows"]}


def _trends(paper: dict[tuple[str, str], Mapping[str, Any]]) -> list[Claim]:
    out = []
    for obj in PASSIVE:
        adj, diag = paper[("target_adjacent", obj)], paper[("target_diagonal", obj)]
        out.append(
            Claim(
                f"interference-adjacent-above-diagonal-{obj}",
                SECTION_TABLE,
                "Interference scales with the shared actuators: target reaching moves a "
                f"passive {obj} on the edge-adjacent module more than on the diagonal one.",
                f"RMSE_xy {_mm(_paper_rmse(adj['none']))} vs {_mm(_paper_rmse(diag['none']))}",
                PART,
                f"target_adjacent and target_diagonal, {obj}, none (every seed)",
                partial(ir.adjacent_above_diagonal, obj=obj),
                FIGURES["target_adjacent"],
            )
        )
        out.append(
            Claim(
                f"interference-opposite-lost-{obj}",
                SECTION_TABLE,
                f"Passing opposite to the passive module without compensation loses the {obj}.",
                str(paper[("passing_opposite", obj)]["none"]),
                PART,
                f"passing_opposite, {obj}, none (every seed)",
                partial(ir.lost_without_compensation, obj=obj, scenario="passing_opposite"),
                FIGURES["passing_opposite"],
            )
        )
    return out


def _strategies(paper: dict[tuple[str, str], Mapping[str, Any]]) -> list[Claim]:
    out = []
    for strategy, scenario in STRATEGY_SCENARIO.items():
        for obj in PASSIVE:
            row = paper[(scenario, obj)]
            comp = (
                row.get("half_mirror_rmse")
                if strategy == "half-mirror"
                else _paper_rmse(row["compensated"])
            )
            out.append(
                Claim(
                    f"interference-{strategy}-reduces-{obj}",
                    SECTION_TABLE,
                    f"The paper's {strategy} compensation reduces the passive {obj}'s "
                    f"RMSE_xy ({scenario}).",
                    f"RMSE_xy {_mm(_paper_rmse(row['none']))} → {_mm(comp)}",
                    PART,
                    f"{scenario}, {obj}, none and {strategy} (every seed)",
                    partial(ir.strategy_reduces, obj=obj, scenario=scenario, strategy=strategy),
                    FIGURES[scenario],
                )
            )
    for obj in PASSIVE:
        row = paper[("passing_opposite", obj)]
        out.append(
            Claim(
                f"interference-half-mirror-between-{obj}",
                SECTION_TABLE,
                "Half-mirror compensation (half the passing height) yields values between no "
                f"compensation and full-mirror ({obj}, passing opposite).",
                f"none {_mm(_paper_rmse(row['none']))}, half-mirror "
                f"{_mm(row['half_mirror_rmse'])}, full-mirror "
                f"{_mm(_paper_rmse(row['compensated']))}",
                PART,
                f"passing_opposite, {obj}, none, half-mirror, full-mirror (every seed)",
                partial(ir.half_between, obj=obj, scenario="passing_opposite"),
                FIGURES["passing_opposite"],
            )
        )
    return out


def _table_two(paper: dict[tuple[str, str], Mapping[str, Any]]) -> list[Claim]:
    out = []
    for (scenario, obj), row in paper.items():
        cells: list[tuple[str, Any]] = [("none", _paper_rmse(row["none"]))]
        for strategy in SCENARIOS[scenario].paper:
            value = (
                row.get("half_mirror_rmse")
                if strategy == "half-mirror"
                else _paper_rmse(row.get("compensated"))
            )
            if value is not None:
                cells.append((strategy, value))
        paper_text = ", ".join(f"{s} {_mm(v)}" for s, v in cells)
        out.append(
            Claim(
                f"interference-table2-{scenario}-{obj}",
                SECTION_TABLE,
                f"Table II, {scenario}, {obj}: our RMSE_xy within a factor of "
                f"{ir.FACTOR:g} of the paper's.",
                paper_text,
                PART,
                f"{scenario}, {obj}: " + ", ".join(s for s, _ in cells) + " (every seed)",
                partial(ir.table_two_row, obj=obj, scenario=scenario, cells=tuple(cells)),
                FIGURES[scenario],
            )
        )
    return out


def _discussion(paper: dict[tuple[str, str], Mapping[str, Any]]) -> list[Claim]:
    target = (paper[("target_adjacent", "sphere")], paper[("target_adjacent", "puck")])
    passing = (
        paper[("passing_perpendicular", "puck")],
        paper[("passing_perpendicular", "sphere")],
    )
    return [
        Claim(
            "interference-sphere-more-sensitive-target",
            SECTION_DISCUSSION,
            "Spherical objects are more sensitive during target reaching: the passive sphere "
            "moves more than the puck (adjacent, no compensation).",
            f"RMSE_xy {_mm(target[0]['none']['rmse'])} vs {_mm(target[1]['none']['rmse'])}",
            PART,
            "target_adjacent, sphere and puck, none",
            partial(
                ir.larger_for,
                scenario="target_adjacent",
                metric="rmse",
                larger="sphere",
                smaller="puck",
            ),
            FIGURES["target_adjacent"],
        ),
        Claim(
            "interference-puck-drifts-passing",
            SECTION_DISCUSSION,
            "Flat objects drift more permanently during passing: the passive puck's final "
            "displacement exceeds the sphere's (perpendicular, no compensation).",
            f"d_final {_mm(passing[0]['none']['d_final'])} vs {_mm(passing[1]['none']['d_final'])}",
            PART,
            "passing_perpendicular, puck and sphere, none",
            partial(
                ir.larger_for,
                scenario="passing_perpendicular",
                metric="d_final",
                larger="puck",
                smaller="sphere",
            ),
            FIGURES["passing_perpendicular"],
        ),
    ]


def interference_claims(ref: Mapping[str, Any]) -> list[Claim]:
    """Table II's trends, strategies and rows, and the Discussion's two object claims."""
    paper = _rows(ref)
    return [*_trends(paper), *_strategies(paper), *_table_two(paper), *_discussion(paper)]

"""Each claim of ``mantagrid reproduce`` decided on hand-made rows: holds, does not hold,
and not measured when its rows are missing (never holds)."""

from __future__ import annotations

from typing import Any

import pytest

from mantagrid.experiments.reference import paper_reference
from mantagrid.reproduce.claims import claim_by_id, claims, judge_all
from mantagrid.reproduce.plan import PARTS
from mantagrid.reproduce.rules import FAILS, HOLDS, NOT_MEASURED


def verdict(claim_id: str, rows: list[dict[str, Any]]) -> str:
    return claim_by_id(claim_id).decide(rows).verdict


# ------------------------------------------------------------------------------ the claims
def test_claim_ids_are_unique_and_every_part_is_in_the_plan() -> None:
    ids = [c.id for c in claims()]
    assert len(ids) == len(set(ids))
    assert {c.part for c in claims()} <= {p.name for p in PARTS}


def test_the_papers_values_come_from_the_reference_file() -> None:
    ref = paper_reference()
    limit = ref["experiments"]["passing"]["mean_positional_deviation_m"]["max"]
    assert claim_by_id("passing-timed-sphere").paper == f"within {limit} m"
    adjacent = ref["interference"]["rows"][0]
    assert adjacent["scenario"] == "target_adjacent" and adjacent["object"] == "sphere"
    paper = claim_by_id("interference-table2-target_adjacent-sphere").paper
    assert f"none {1000 * adjacent['none']['rmse']:.0f} mm" in paper
    # the paper's objects of each experiment each get a passing claim (disk = our puck)
    for mode in ("timed", "closed-loop"):
        for obj in ref["experiments"]["passing"]["objects"]:
            claim_by_id(f"passing-{mode}-{obj}")


def test_closed_loop_claims_are_marked_as_ours() -> None:
    assert claim_by_id("passing-closed-loop-puck").ours_rule
    assert not claim_by_id("passing-timed-puck").ours_rule


def test_a_part_without_rows_leaves_its_claims_not_measured_never_holding() -> None:
    results = judge_all({})
    assert {r.judgement.verdict for r in results} == {NOT_MEASURED}
    assert {r.verdict_text for r in results} == {"not measured (not run)"}
    parts = {p.name: [] for p in PARTS}
    quick = judge_all(parts, quick=True)
    assert {r.verdict_text for r in quick} == {"not measured (quick)"}
    assert {r.verdict_text for r in judge_all(parts)} == {"not measured"}


# ------------------------------------------------------------------------------ passing
def passing_row(obj: str, offset: float, *, success: bool = True, mode: str = "timed") -> Any:
    """Straight legs at ``y = offset``: two rows at +d and -d deviate d from their mean."""
    leg = [[x / 10, offset] for x in range(11)]
    return {"object": obj, "mode": mode, "grid": "2x2", "success": success, "legs": [leg, leg]}


def test_passing_within_the_limit_holds_and_just_outside_does_not() -> None:
    assert (
        verdict("passing-timed-sphere", [passing_row("sphere", d) for d in (0.029, -0.029)])
        == HOLDS
    )
    assert (
        verdict("passing-timed-sphere", [passing_row("sphere", d) for d in (0.031, -0.031)])
        == FAILS
    )


def test_passing_with_a_lost_trial_does_not_hold() -> None:
    rows = [
        passing_row("puck", 0.0),
        passing_row("puck", 0.001),
        passing_row("puck", 0, success=False),
    ]
    result = claim_by_id("passing-timed-puck").decide(rows)
    assert result.verdict == FAILS and "2 of 3" in result.ours


def test_passing_needs_two_trials_of_its_object_and_mode() -> None:
    assert verdict("passing-timed-cube", [passing_row("cube", 0.0)]) == NOT_MEASURED
    other_mode = [passing_row("cube", 0.0, mode="closed-loop") for _ in range(3)]
    assert verdict("passing-timed-cube", other_mode) == NOT_MEASURED
    assert verdict("passing-closed-loop-cube", other_mode) == HOLDS


# ------------------------------------------------------------------------------ directional
def squares(obj: str, center: Any, left: Any, right: Any, mode: str = "closed-loop") -> Any:
    rows = []
    for direction, side in (("center", center), ("left", left), ("right", right)):
        rows.append(
            {
                "object": obj,
                "mode": mode,
                "direction": direction,
                "success": side is not None,
                "outcome": "reached" if side is not None else "lost",
                "crossings": 8 if side is not None else 1,
                "square_side_m": side,
            }
        )
    return rows


def test_three_distinguishable_squares() -> None:
    claim = "directional-closed-loop-sphere"
    assert verdict(claim, squares("sphere", 0.50, 0.25, 0.73)) == HOLDS
    assert verdict(claim, squares("sphere", 0.50, 0.47, 0.73)) == FAILS  # 3 cm: not apart
    assert verdict(claim, squares("sphere", 0.50, 0.25, None)) == FAILS  # right lost
    assert verdict(claim, squares("sphere", 0.50, 0.25, 0.73)[:2]) == NOT_MEASURED
    assert verdict("directional-timed-sphere", squares("sphere", 0.5, 0.25, 0.73)) == NOT_MEASURED


def test_the_cube_mostly_central() -> None:
    claim = "directional-closed-loop-cube"
    assert verdict(claim, squares("cube", 0.51, 0.49, 0.70)) == HOLDS  # two of three central
    assert verdict(claim, squares("cube", 0.51, 0.25, 0.75)) == FAILS  # only the center
    assert verdict(claim, squares("cube", 0.51, None, 0.50)) == FAILS  # one lost
    assert verdict(claim, squares("egg", 0.5, 0.5, 0.5)) == NOT_MEASURED


# ------------------------------------------------------------------------------ target reaching
OBJECTS = ("sphere", "cube", "puck", "apple", "cylinder", "egg", "dice")


def reaching(errors: dict[str, float], *, failed: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    return [
        {
            "grid": "2x2",
            "mode": "closed-loop",
            "object": obj,
            "success": obj not in failed,
            "outcome": "lost" if obj in failed else "reached",
            "final_error_m": error,
        }
        for obj, error in errors.items()
    ]


def test_target_reaching_seven_of_seven_with_a_small_mean() -> None:
    claim = "target-reaching-closed-loop"
    assert verdict(claim, reaching(dict.fromkeys(OBJECTS, 0.01))) == HOLDS
    assert verdict(claim, reaching(dict.fromkeys(OBJECTS, 0.021))) == FAILS  # mean >= 0.02
    assert verdict(claim, reaching({**dict.fromkeys(OBJECTS, 0.01), "egg": 0.031})) == FAILS
    assert verdict(claim, reaching(dict.fromkeys(OBJECTS, 0.01), failed=("apple",))) == FAILS
    assert verdict(claim, reaching(dict.fromkeys(OBJECTS[:6], 0.01))) == NOT_MEASURED
    assert verdict("target-reaching-timed", reaching(dict.fromkeys(OBJECTS, 0.01))) == NOT_MEASURED


# ------------------------------------------------------------------------------ multi-object
def multi(case: str, *runs: tuple[float | None, float | None]) -> list[dict[str, Any]]:
    return [
        {
            "case": case,
            "seed": seed,
            "per_object": [
                {"object": name, "success": e is not None and e <= 0.03, "final_error_m": e}
                for name, e in zip(("puck", "sphere"), errors, strict=True)
            ],
        }
        for seed, errors in enumerate(runs)
    ]


def test_multi_object_every_object_in_every_run() -> None:
    claim = "multi-object-2x2-paper"
    assert verdict(claim, multi("2x2-paper", (0.02, 0.01), (0.025, 0.029))) == HOLDS
    assert verdict(claim, multi("2x2-paper", (0.02, 0.01), (0.31, 0.01))) == FAILS
    assert verdict(claim, multi("2x2-paper", (None, 0.01))) == FAILS
    assert verdict(claim, multi("3x3-two-spheres", (0.01, 0.01))) == NOT_MEASURED


# ------------------------------------------------------------------------------ interference
def passive(
    scenario: str,
    obj: str,
    strategy: str,
    rmse: float | None,
    *,
    lost: bool = False,
    d_final: float | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    entry = {
        "module": 2,
        "distance": 1,
        "rmse": rmse,
        "d_max": rmse,
        "d_final": rmse if d_final is None else d_final,
        "lost": lost or rmse is None,
        "off_platform": rmse is None,
    }
    return {
        "scenario": scenario,
        "object": obj,
        "strategy": strategy,
        "grid": "2x2",
        "seed": seed,
        "passive": [entry],
    }


def test_edge_adjacent_above_diagonal() -> None:
    claim = "interference-adjacent-above-diagonal-puck"
    rows = [passive("target_adjacent", "puck", "none", 0.003)]
    assert verdict(claim, [*rows, passive("target_diagonal", "puck", "none", 0.002)]) == HOLDS
    assert verdict(claim, [*rows, passive("target_diagonal", "puck", "none", 0.004)]) == FAILS
    assert verdict(claim, rows) == NOT_MEASURED
    # a tenth of a millimetre (the measurement floor) is not a trend
    assert verdict(claim, [*rows, passive("target_diagonal", "puck", "none", 0.00292)]) == FAILS
    # an object that left the platform ranks above any measured one
    lost = [passive("target_adjacent", "puck", "none", None)]
    assert verdict(claim, [*lost, passive("target_diagonal", "puck", "none", 0.1)]) == HOLDS


def test_opposite_passing_loses_the_object_in_every_repeat() -> None:
    claim = "interference-opposite-lost-sphere"
    rows = [passive("passing_opposite", "sphere", "none", 0.2, lost=True, seed=s) for s in range(3)]
    assert verdict(claim, rows) == HOLDS
    rows[2] = passive("passing_opposite", "sphere", "none", 0.001, seed=2)
    assert verdict(claim, rows) == FAILS
    assert verdict(claim, [passive("passing_opposite", "puck", "none", None)]) == NOT_MEASURED


@pytest.mark.parametrize(
    ("strategy", "scenario"),
    [
        ("stabilise", "target_adjacent"),
        ("mirror", "passing_perpendicular"),
        ("full-mirror", "passing_opposite"),
        ("half-mirror", "passing_opposite"),
    ],
)
def test_each_paper_strategy_reduces_rmse(strategy: str, scenario: str) -> None:
    claim = f"interference-{strategy}-reduces-sphere"
    none = passive(scenario, "sphere", "none", 0.010)
    assert verdict(claim, [none, passive(scenario, "sphere", strategy, 0.005)]) == HOLDS
    assert verdict(claim, [none, passive(scenario, "sphere", strategy, 0.0098)]) == FAILS  # 2 %
    assert verdict(claim, [none, passive(scenario, "sphere", strategy, 0.02)]) == FAILS
    lost = passive(scenario, "sphere", strategy, 0.004, lost=True)
    assert verdict(claim, [none, lost]) == FAILS  # lower RMSE, but it loses the object
    off = passive(scenario, "sphere", "none", None)
    assert verdict(claim, [off, passive(scenario, "sphere", strategy, 0.005)]) == HOLDS
    assert verdict(claim, [none]) == NOT_MEASURED


def test_half_mirror_strictly_between() -> None:
    claim = "interference-half-mirror-between-puck"

    def rows(none: float | None, half: float | None, full: float | None) -> Any:
        return [
            passive("passing_opposite", "puck", s, v)
            for s, v in (("none", none), ("half-mirror", half), ("full-mirror", full))
        ]

    assert verdict(claim, rows(None, 0.03, 0.01)) == HOLDS  # the paper's: none lost
    assert verdict(claim, rows(0.05, 0.03, 0.01)) == HOLDS
    assert verdict(claim, rows(0.05, 0.01, 0.03)) == FAILS
    assert verdict(claim, rows(None, None, 0.01)) == FAILS  # half lost as well
    assert verdict(claim, rows(0.05, 0.03, 0.01)[:2]) == NOT_MEASURED


def test_table_two_rows_within_a_factor_of_two() -> None:
    claim = "interference-table2-target_adjacent-sphere"  # paper: none 0.217, stabilise 0.047
    good = [
        passive("target_adjacent", "sphere", "none", 0.11),
        passive("target_adjacent", "sphere", "stabilise", 0.09),
    ]
    assert verdict(claim, good) == HOLDS
    assert (
        verdict(claim, [good[0], passive("target_adjacent", "sphere", "stabilise", 0.1)]) == FAILS
    )
    assert verdict(claim, [passive("target_adjacent", "sphere", "none", 0.1), good[1]]) == FAILS
    assert verdict(claim, good[:1]) == NOT_MEASURED
    # the paper's "lost" is matched by an object lost in every repeat
    opposite = "interference-table2-passing_opposite-puck"  # lost; 0.009 full; 0.026 half
    rows = [
        passive("passing_opposite", "puck", "none", 0.3, lost=True),
        passive("passing_opposite", "puck", "full-mirror", 0.01),
        passive("passing_opposite", "puck", "half-mirror", 0.02),
    ]
    assert verdict(opposite, rows) == HOLDS
    rows[0] = passive("passing_opposite", "puck", "none", 0.3)
    assert verdict(opposite, rows) == FAILS


def test_discussion_object_claims() -> None:
    claim = "interference-puck-drifts-passing"
    rows = [
        passive("passing_perpendicular", "puck", "none", 0.05, d_final=0.14),
        passive("passing_perpendicular", "sphere", "none", 0.04, d_final=0.04),
    ]
    assert verdict(claim, rows) == HOLDS
    rows[0] = passive("passing_perpendicular", "puck", "none", 0.05, d_final=0.03)
    assert verdict(claim, rows) == FAILS
    assert verdict(claim, rows[:1]) == NOT_MEASURED

"""Algorithm 1's ladder and the rule that derives a schedule from its outcomes."""

from __future__ import annotations

import itertools
import math
from typing import Any

from mantagrid.control.passing import RetryPolicy
from mantagrid.experiments.schedules import BASE_SCHEDULE, derive, ladder
from mantagrid.experiments.schedules.experiment import JITTER_M, start_offset


def test_the_ladder_grows_h_and_t_by_the_retry_policy_and_caps_them() -> None:
    rungs = ladder()
    policy = RetryPolicy()
    assert rungs[0] == BASE_SCHEDULE
    for low, high in itertools.pairwise(rungs):
        assert math.isclose(high.h_raise_m, min(low.h_raise_m * policy.h_growth, policy.h_max_m))
        assert math.isclose(
            high.t_raise_s, min(low.t_raise_s * policy.t_growth, policy.t_raise_max_s)
        )
    assert rungs[-1].h_raise_m == policy.h_max_m  # the last rung is at the stroke


def _rows(obj: str, outcomes: dict[int, list[str]]) -> list[dict[str, Any]]:
    rungs = ladder()
    return [
        {
            "object": obj,
            "rung": rung,
            "h_raise_m": rungs[rung].h_raise_m,
            "t_raise_s": rungs[rung].t_raise_s,
            "t_settle_s": rungs[rung].t_settle_s,
            "outcome": outcome,
        }
        for rung, results in outcomes.items()
        for outcome in results
    ]


def test_derive_takes_the_first_rung_where_every_attempt_arrived() -> None:
    rows = _rows(
        "puck",
        {
            0: ["short", "short"],
            1: ["arrived", "short"],
            2: ["arrived"] * 2,
            3: ["arrived", "lost"],
            4: ["arrived"] * 2,
        },
    )
    derived = derive(rows)["puck"]
    assert derived["rung"] == 2 and derived["all_arrived"]
    assert derived["h_raise_m"] == round(ladder()[2].h_raise_m, 4)


def test_derive_without_a_complete_rung_takes_the_most_arrivals_and_says_so() -> None:
    rows = _rows(
        "dice", {0: ["short"] * 2, 1: ["arrived", "short"], 2: ["arrived", "lost"], 3: ["lost"] * 2}
    )
    derived = derive(rows)["dice"]
    assert derived["rung"] == 1 and not derived["all_arrived"]
    assert derived["arrived"] == 1 and derived["attempts"] == 2


def test_the_starts_are_the_centre_and_points_within_the_jitter() -> None:
    assert start_offset(0) == (0.0, 0.0)
    for seed in range(1, 20):
        x, y = start_offset(seed)
        assert 0.0 < math.hypot(x, y) <= JITTER_M
    assert start_offset(1) == start_offset(1)

"""The paper's trends as sentences: checked against summaries whose answer is known."""

from __future__ import annotations

from typing import Any

from mantagrid.experiments.interference.comparison import comparison


def _entry(strategy: str, rmse: float | None, lost: str = "0/1") -> dict[str, Any]:
    return {
        "scenario": "passing_opposite",
        "object": "sphere",
        "strategy": strategy,
        "rmse": rmse,
        "delta_rmse_pct": None,
        "lost": lost,
        "off_platform": lost,
    }


def _line(text: str) -> str:
    return next(line for line in text.splitlines() if "half-mirror (" in line)


def test_half_mirror_between_a_lost_none_and_full_mirror_holds() -> None:
    summary = [
        _entry("none", None, "1/1"),
        _entry("half-mirror", 0.03),
        _entry("full-mirror", 0.01),
    ]
    assert _line(comparison(summary)).endswith(": holds")


def test_half_mirror_worse_than_none_does_not_hold() -> None:
    summary = [_entry("none", 0.02), _entry("half-mirror", 0.05), _entry("full-mirror", 0.01)]
    assert _line(comparison(summary)).endswith("does NOT hold")

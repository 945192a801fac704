"""Algorithm 1's escalation ladder and the rule that picks a schedule from its outcomes."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from mantagrid.control.passing import PassingSchedule, RetryPolicy, retry_schedules

BASE_SCHEDULE = PassingSchedule(h_raise_m=0.05, t_raise_s=0.9, t_settle_s=3.0)
"""Where the ladder starts: the taut sheet's sphere schedule."""
RUNGS = 7
"""The base and six escalations: by then ``h_raise`` is at the 0.2 m stroke."""


def ladder(
    base: PassingSchedule = BASE_SCHEDULE,
    policy: RetryPolicy | None = None,
    rungs: int = RUNGS,
) -> list[PassingSchedule]:
    """The schedules of Algorithm 1's attempts from ``base``: the base, then escalations."""
    policy = (policy or RetryPolicy()).model_copy(update={"max_retries": rungs - 1})
    return retry_schedules(base, policy)


def derive(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per object: the first rung at which every attempt arrived (``rung``, the schedule,
    ``all_arrived`` True), or, where no rung did, the rung with the most arrivals (lowest
    first; ``all_arrived`` False). Rows carry ``object``, ``rung``, ``h_raise_m``,
    ``t_raise_s``, ``t_settle_s`` and ``outcome`` (``arrived`` counts)."""
    derived: dict[str, dict[str, Any]] = {}
    for obj in sorted({str(r["object"]) for r in rows}):
        by_rung: dict[int, list[Mapping[str, Any]]] = {}
        for r in rows:
            if r["object"] == obj:
                by_rung.setdefault(int(r["rung"]), []).append(r)
        scored = []
        for rung in sorted(by_rung):
            group = by_rung[rung]
            arrived = sum(r["outcome"] == "arrived" for r in group)
            scored.append((rung, arrived, len(group)))
        complete = [s for s in scored if s[1] == s[2]]
        rung, arrived, total = complete[0] if complete else max(scored, key=lambda s: (s[1], -s[0]))
        first = by_rung[rung][0]
        derived[obj] = {
            "rung": rung,
            "arrived": arrived,
            "attempts": total,
            "all_arrived": arrived == total,
            "h_raise_m": round(float(first["h_raise_m"]), 4),
            "t_raise_s": round(float(first["t_raise_s"]), 3),
            "t_settle_s": float(first["t_settle_s"]),
        }
    return derived

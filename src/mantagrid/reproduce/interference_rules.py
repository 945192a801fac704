"""The decisions of the interference claims (Table II and the Discussion): pure functions
of the interference experiment's result rows (2x2), through its own summary
(:func:`mantagrid.experiments.interference.metrics.summarise`: means over repeats per
scenario, object and strategy).

A passive object that left the platform has no RMSE_xy: it ranks worse than any measured
one. A claim whose scenario, object or strategy has no rows is ``not measured``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from mantagrid.experiments.interference.comparison import NEGLIGIBLE_PCT
from mantagrid.experiments.interference.metrics import summarise
from mantagrid.experiments.interference.scenarios import MEASURABLE_RMSE_M
from mantagrid.reproduce.rules import Judgement, Rows, not_measured, verdict

Entry = Mapping[str, Any]

FACTOR = 2.0
"""Table II's numbers are matched when ours are within this factor of the paper's."""


def _entries(rows: Rows) -> dict[tuple[str, str, str], Entry]:
    paper_grid = [r for r in rows if r.get("grid") == "2x2"]
    summary = summarise(paper_grid) if paper_grid else []
    return {(s["scenario"], s["object"], s["strategy"]): s for s in summary}


def _find(
    rows: Rows, wanted: Sequence[tuple[str, str, str]]
) -> tuple[list[Entry], Judgement | None]:
    entries = _entries(rows)
    missing = [w for w in wanted if w not in entries]
    if missing:
        text = ", ".join(f"{s} {o} {k}" for s, o, k in missing)
        return [], not_measured(f"no rows for {text}")
    return [entries[w] for w in wanted], None


def clearly_above(a: float, b: float) -> bool:
    """``a`` exceeds ``b`` by more than the measurement floor (0.1 mm) and by more than
    NEGLIGIBLE_PCT (5 %) of ``b``: a tenth of a millimetre is not a trend."""
    if a == float("inf"):
        return b < float("inf")
    return a - b > MEASURABLE_RMSE_M and a > b * (1 + NEGLIGIBLE_PCT / 100)


def _rank(entry: Entry) -> float:
    return float("inf") if entry.get("rmse") is None else float(entry["rmse"])


def _lost(entry: Entry) -> tuple[int, int]:
    k, _, n = str(entry["lost"]).partition("/")
    return int(k), int(n)


def rmse_text(entry: Entry) -> str:
    """RMSE_xy in mm, with the repeats in which the object left its module."""
    k, n = _lost(entry)
    rmse = "off the platform" if entry.get("rmse") is None else f"{1000 * entry['rmse']:.1f} mm"
    return rmse + (f" (lost {k}/{n})" if k else "")


def adjacent_above_diagonal(rows: Rows, *, obj: str, suffix: str = "") -> Judgement:
    """Target reaching without compensation moves a passive ``obj`` on the edge-adjacent
    module (two shared actuators) clearly more than on the diagonal one (one)."""
    found, missing = _find(
        rows,
        [(f"target_adjacent{suffix}", obj, "none"), (f"target_diagonal{suffix}", obj, "none")],
    )
    if missing:
        return missing
    adjacent, diagonal = found
    ours = f"RMSE_xy adjacent {rmse_text(adjacent)}, diagonal {rmse_text(diagonal)}"
    return Judgement(verdict(clearly_above(_rank(adjacent), _rank(diagonal))), ours)


def lost_without_compensation(rows: Rows, *, obj: str, scenario: str) -> Judgement:
    """Without compensation the passive ``obj`` leaves its module in every repeat."""
    found, missing = _find(rows, [(scenario, obj, "none")])
    if missing:
        return missing
    k, n = _lost(found[0])
    ours = f"left its module in {k} of {n} repeats; {rmse_text(found[0])}"
    return Judgement(verdict(n > 0 and k == n), ours)


def strategy_reduces(rows: Rows, *, obj: str, scenario: str, strategy: str) -> Judgement:
    """``strategy`` lowers the passive ``obj``'s RMSE_xy against ``none`` by at least
    NEGLIGIBLE_PCT (5 %) and loses it in no more repeats (a lost object ranks worst)."""
    found, missing = _find(rows, [(scenario, obj, "none"), (scenario, obj, strategy)])
    if missing:
        return missing
    none, comp = found
    delta = comp.get("delta_rmse_pct")
    ours = f"RMSE_xy none {rmse_text(none)}, {strategy} {rmse_text(comp)}"
    if delta is not None:
        ours += f" (ΔRMSE {delta:.0f} %)"
    keeps = _lost(comp)[0] <= _lost(none)[0]
    if _rank(none) == float("inf"):
        lower = _rank(comp) < float("inf")
    else:
        lower = _rank(comp) <= _rank(none) * (1 - NEGLIGIBLE_PCT / 100)
    return Judgement(verdict(keeps and lower), ours)


def half_between(rows: Rows, *, obj: str, scenario: str) -> Judgement:
    """Half-mirror's RMSE_xy lies strictly between full-mirror's and no compensation's."""
    found, missing = _find(
        rows,
        [(scenario, obj, s) for s in ("none", "half-mirror", "full-mirror")],
    )
    if missing:
        return missing
    none, half, full = found
    ours = (
        f"RMSE_xy full-mirror {rmse_text(full)}, half-mirror {rmse_text(half)}, "
        f"none {rmse_text(none)}"
    )
    return Judgement(verdict(_rank(full) < _rank(half) < _rank(none)), ours)


def larger_for(rows: Rows, *, scenario: str, metric: str, larger: str, smaller: str) -> Judgement:
    """Without compensation, ``metric`` of the passive ``larger`` clearly exceeds
    ``smaller``'s (:func:`clearly_above`)."""
    found, missing = _find(rows, [(scenario, larger, "none"), (scenario, smaller, "none")])
    if missing:
        return missing
    big, small = found
    values = [e.get(metric) for e in found]
    ours = ", ".join(
        f"{name} {'off the platform' if v is None else f'{1000 * float(v):.1f} mm'}"
        for name, v in zip((larger, smaller), values, strict=True)
    )
    a = float("inf") if big.get(metric) is None else float(big[metric])
    b = float("inf") if small.get(metric) is None else float(small[metric])
    return Judgement(verdict(clearly_above(a, b)), f"{metric}: {ours}")


def _matches(ours: Entry, paper: Any) -> tuple[bool, str]:
    """Ours against one paper cell (a number, or ``lost``): within :data:`FACTOR`."""
    if paper == "lost":
        k, n = _lost(ours)
        return n > 0 and k == n, f"ours {rmse_text(ours)} vs paper lost"
    if ours.get("rmse") is None:
        return False, f"ours off the platform vs paper {1000 * float(paper):.1f} mm"
    ratio = float(ours["rmse"]) / float(paper)
    within = 1 / FACTOR <= ratio <= FACTOR
    return within, f"ours {rmse_text(ours)} vs paper {1000 * float(paper):.1f} mm (×{ratio:.2g})"


def table_two_row(
    rows: Rows, *, obj: str, scenario: str, cells: Sequence[tuple[str, Any]]
) -> Judgement:
    """A Table II row: each of ``cells`` (our strategy, the paper's RMSE_xy or ``lost``)
    within a factor of 2 of the paper's."""
    found, missing = _find(rows, [(scenario, obj, strategy) for strategy, _ in cells])
    if missing:
        return missing
    results = [_matches(entry, paper) for entry, (_, paper) in zip(found, cells, strict=True)]
    ours = "; ".join(
        f"{strategy}: {text}" for (strategy, _), (_, text) in zip(cells, results, strict=True)
    )
    return Judgement(verdict(all(ok for ok, _ in results)), ours)

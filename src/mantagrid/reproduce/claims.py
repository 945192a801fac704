"""The paper's claims as data, claim by claim.

Each :class:`Claim` has an id, the paper's statement, the paper's value (read from
``data/paper-reference.yaml`` through :func:`~mantagrid.experiments.reference.paper_reference`,
never retyped), the part of the reproduction whose rows judge it (a folder of
:mod:`mantagrid.reproduce.plan`) and which rows, and a pure decision (``rules``,
``interference_rules``) that says ``holds`` / ``does not hold`` / ``not measured`` with our
value as text. ``ours_rule`` marks claims judged on our method (closed-loop passing) rather
than the paper's: they are reported as ours.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache, partial
from typing import Any

from mantagrid.experiments.reference import paper_reference
from mantagrid.objects import ALIASES
from mantagrid.reproduce import rules
from mantagrid.reproduce.rules import NOT_MEASURED, Judgement, Rows

Decide = Callable[[Rows], Judgement]
MODES = (("timed", "the paper's open-loop passing"), ("closed-loop", "our closed-loop passing"))


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and how our rows decide it."""

    id: str
    section: str
    statement: str
    paper: str
    part: str
    rows: str
    decide: Decide
    figure: str | None = None
    """A file in the part's folder that shows what the claim is judged on."""
    ours_rule: bool = False


@dataclass(frozen=True)
class ClaimResult:
    """A claim decided: the judgement, and what made it (the part's command, figure)."""

    claim: Claim
    judgement: Judgement
    command: str = ""
    note: str = ""
    """Why a claim is not measured: ``quick`` (not in the quick subset) or ``not run``."""

    @property
    def verdict_text(self) -> str:
        """The verdict, with the note: ``not measured (quick)``."""
        verdict = self.judgement.verdict
        return f"{verdict} ({self.note})" if self.note else verdict


def _object(name: str) -> str:
    return ALIASES.get(name, name)


def _passing(ref: Mapping[str, Any]) -> list[Claim]:
    passing = ref["experiments"]["passing"]
    limit = float(passing["mean_positional_deviation_m"]["max"])
    return [
        Claim(
            f"passing-{mode}-{_object(obj)}",
            "Object passing M0 → M2 → M0 (§IV-A)",
            "The mean positional deviation across three trials remained within "
            f"{limit} m for every object ({_object(obj)}; {words}).",
            f"within {limit} m",
            f"passing-{mode}",
            f"passing rows of the {_object(obj)}, mode {mode}, 2x2",
            partial(rules.passing_deviation, obj=_object(obj), mode=mode, limit_m=limit),
            "passing.png",
            ours_rule=mode == "closed-loop",
        )
        for mode, words in MODES
        for obj in passing["objects"]
    ]


def _directional(ref: Mapping[str, Any]) -> list[Claim]:
    claim = str(ref["experiments"]["directional"]["claim"])
    rolling, _, cube = claim.partition("; ")
    pitch = float(ref["platform"]["actuator_pitch_m"])
    out = []
    for mode, words in MODES:
        for obj in ("sphere", "egg"):
            out.append(
                Claim(
                    f"directional-{mode}-{obj}",
                    "Directional passing on the square M0→M2→M3→M1 (§IV-B)",
                    f"The {obj} traces three distinguishable squares ({words}).",
                    rolling,
                    f"directional-{mode}",
                    f"directional rows of the {obj} (center, left, right), mode {mode}",
                    partial(rules.three_squares, obj=obj, mode=mode),
                    "directional.png",
                    ours_rule=mode == "closed-loop",
                )
            )
        out.append(
            Claim(
                f"directional-{mode}-cube",
                "Directional passing on the square M0→M2→M3→M1 (§IV-B)",
                f"The cube mostly follows the central path ({words}).",
                cube,
                f"directional-{mode}",
                f"directional rows of the cube (center, left, right), mode {mode}",
                partial(rules.mostly_central, obj="cube", mode=mode, normal_side_m=pitch),
                "directional.png",
                ours_rule=mode == "closed-loop",
            )
        )
    return out


def _target_and_multi(ref: Mapping[str, Any]) -> list[Claim]:
    target = ref["experiments"]["target_reaching"]
    threshold, mean_max = float(target["threshold_m"]), float(target["mean_error_m"]["max"])
    objects = [_object(o) for o in target["objects"]]
    out = [
        Claim(
            f"target-reaching-{mode}",
            "Target reaching (§IV-C)",
            f"Every object ({len(objects)}) reaches its target within {threshold} m on 2x2, "
            f"mean error under {mean_max} m ({words} between modules).",
            f"{len(objects)} / {len(objects)} within {threshold} m, mean < {mean_max} m",
            "target-reaching",
            f"target-reaching rows on 2x2, mode {mode}, every object",
            partial(
                rules.target_reaching,
                objects=objects,
                mode=mode,
                threshold_m=threshold,
                mean_max_m=mean_max,
            ),
            "target-reaching.png",
            ours_rule=mode == "closed-loop",
        )
        for mode, words in MODES
    ]
    multi = ref["experiments"]["multi_object"]
    for case, key, where in (
        ("2x2-paper", "hardware_2x2", "the 2x2 hardware: a disk M0 → M3, a sphere M3 → M1"),
        ("3x3-two-spheres", "simulation_3x3", "3x3 in simulation: two spheres"),
    ):
        limit = float(multi[key]["threshold_m"])
        out.append(
            Claim(
                f"multi-object-{case}",
                "Multi-object manipulation (§IV-D)",
                f"Objects manipulated at once each reach their target within {limit} m ({where}).",
                f"{multi[key]['success']} within {limit} m",
                "multi-object",
                f"multi-object rows of the case {case} (every seed; closed-loop passing)",
                partial(rules.every_object_reached, case=case, threshold_m=limit),
                f"{case}-closed-loop.png",
                ours_rule=True,
            )
        )
    return out


@lru_cache(maxsize=1)
def claims() -> tuple[Claim, ...]:
    """Every claim, in the report's order."""
    from mantagrid.reproduce.interference_claims import interference_claims

    ref = paper_reference()
    return (
        *_passing(ref),
        *_directional(ref),
        *_target_and_multi(ref),
        *interference_claims(ref),
    )


def claim_by_id(claim_id: str) -> Claim:
    for claim in claims():
        if claim.id == claim_id:
            return claim
    raise KeyError(claim_id)


def judge_all(
    rows_by_part: Mapping[str, Sequence[Mapping[str, Any]]],
    *,
    quick: bool = False,
    commands: Mapping[str, str] | None = None,
) -> list[ClaimResult]:
    """Every claim decided on the rows of its part. A part missing from ``rows_by_part``
    did not run: its claims are ``not measured (not run)``; a claim whose rows are missing
    from a quick run's part is ``not measured (quick)``."""
    out = []
    for claim in claims():
        judgement = claim.decide(rows_by_part.get(claim.part, []))
        note = ""
        if judgement.verdict == NOT_MEASURED:
            note = "not run" if claim.part not in rows_by_part else "quick" if quick else ""
        command = (commands or {}).get(claim.part, "")
        out.append(ClaimResult(claim, judgement, command, note))
    return out

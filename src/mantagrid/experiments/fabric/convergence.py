"""``fabric-convergence``: the draped sheet's measures at 4, 8, 12 and 16 cells per module."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from mantagrid.experiments.fabric import measures
from mantagrid.experiments.fabric.sheets import (
    sheet_config_mapping,
    sheet_fingerprint,
    sheet_params,
    sheet_platform,
)
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext, experiment_command
from mantagrid.experiments.tables import fmt, markdown_table
from mantagrid.experiments.trials import Trial
from mantagrid.layout import Layout

RESOLUTIONS = (4, 8, 12, 16)
QUICK_RESOLUTIONS = (4, 6)
TOLERANCE = 0.10
"""A resolution is converged when every measure changes by under this at the next finer one."""


ADJACENT_SEEDS = 3
"""Placements of the adjacent target-reaching scenario averaged (one seed is noisy)."""


def _adjacent_rmse(params: Mapping[str, Any], runs_dir: Path) -> dict[str, Any]:
    """The passive sphere's RMSE_xy in the adjacent target-reaching scenario, no
    compensation (interference's ``target_adjacent``), averaged over ``ADJACENT_SEEDS``
    placements (a lost sphere counts as the largest RMSE of the others)."""
    from mantagrid.experiments.interference.trial import run_trial

    rows = []
    for seed in range(ADJACENT_SEEDS):
        trial = Trial(
            f"convergence-n{params['cells']}-s{seed}",
            {
                "scenario": "target_adjacent",
                "strategy": "none",
                "object": "sphere",
                "fabric_config": sheet_config_mapping(params),
            },
            seed,
        )
        rows.append(run_trial(trial, runs_dir))
    values = [r["rmse"] for r in rows]
    measured = [v for v in values if v is not None]
    worst = max(measured) if measured else None
    filled = [worst if v is None else v for v in values]
    return {
        "value": None if worst is None else sum(filled) / len(filled),  # type: ignore[arg-type]
        "unit": "m",
        "per_seed": values,
        "active_outcomes": [r["active_outcomes"] for r in rows],
    }


def _on_platform(
    measure: Callable[..., dict[str, Any]], *args: Any
) -> Callable[[Mapping[str, Any], Path], dict[str, Any]]:
    def run(params: Mapping[str, Any], runs_dir: Path) -> dict[str, Any]:
        layout = Layout(2, 2)
        with sheet_platform(params, layout) as platform:
            return measure(platform, layout, *args)

    return run


QUANTITIES: dict[str, tuple[str, Callable[[Mapping[str, Any], Path], dict[str, Any]]]] = {
    "sag": ("module-centre sag, bare (m)", _on_platform(measures.sag, False)),
    "sag_sphere": ("module-centre sag under a sphere (m)", _on_platform(measures.sag, True)),
    "tilt_sphere": (
        "tilt that moves a resting sphere 2 cm (deg)",
        _on_platform(measures.tilt_to_move, "sphere"),
    ),
    "tilt_puck": (
        "tilt that moves a resting puck 2 cm (deg)",
        _on_platform(measures.tilt_to_move, "puck"),
    ),
    "pass_time": (
        "timed pass M0→M1, h = 0.10 m: time to cross (s)",
        _on_platform(measures.timed_pass, "sphere"),
    ),
    "adjacent_rmse": ("passive sphere RMSE_xy, adjacent target reaching (m)", _adjacent_rmse),
}
QUICK_QUANTITIES = ("sag", "sag_sphere")
MEASURE_VERSIONS = {"adjacent_rmse": f"seeds{ADJACENT_SEEDS}"}
"""Stored rows of a measure made another way (fewer seeds) are stale."""


def relative_change(coarse: float | None, fine: float | None) -> float | None:
    """|coarse - fine| / |fine|; 0 when neither has a value, None (unbounded) when one has."""
    if coarse is None and fine is None:
        return 0.0
    if coarse is None or fine is None or fine == 0.0:
        return None
    return abs(coarse - fine) / abs(fine)


def chosen_resolution(
    values: Mapping[str, Mapping[int, float | None]], resolutions: Sequence[int]
) -> int | None:
    """The coarsest resolution whose every measure changes by under ``TOLERANCE`` at the
    next finer one; None when none does."""
    for coarse, fine in itertools.pairwise(resolutions):
        changes = [relative_change(v.get(coarse), v.get(fine)) for v in values.values()]
        if all(c is not None and c < TOLERANCE for c in changes):
            return coarse
    return None


class FabricConvergence:
    """The draped sheet's measures against its mesh resolution, and the one chosen."""

    name = "fabric-convergence"

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        resolutions = QUICK_RESOLUTIONS if options.quick else RESOLUTIONS
        quantities = QUICK_QUANTITIES if options.quick else tuple(QUANTITIES)
        trials = []
        for cells in resolutions:
            params = sheet_params("draped", cells)
            for quantity in quantities:
                trials.append(
                    Trial(
                        f"n{cells}-{quantity}",
                        {**params, "quantity": quantity},
                        0,
                        "+".join(
                            p
                            for p in (sheet_fingerprint(params), MEASURE_VERSIONS.get(quantity))
                            if p
                        ),
                    )
                )
        return trials

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        _, measure = QUANTITIES[trial.params["quantity"]]
        return {**trial.params, **measure(trial.params, runs_dir)}

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        resolutions = sorted({int(r["cells"]) for r in rows})
        values: dict[str, dict[int, float | None]] = {}
        for row in rows:
            values.setdefault(row["quantity"], {})[int(row["cells"])] = row["value"]
        chosen = chosen_resolution(values, resolutions)
        table = convergence_table(values, resolutions)
        verdict = (
            f"Chosen: N = {chosen} (the coarsest whose every measure changes by under "
            f"{TOLERANCE:.0%} at the next finer one)."
            if chosen is not None
            else f"No resolution here is converged to {TOLERANCE:.0%} in every measure."
        )
        notes = (
            "The draped sheet (slack 1.2, its other defaults) on 2x2 at N cells per module; "
            "its rest shape is always the drape computed at 16 cells. Tilts: a plane through "
            "the whole platform about the y axis, raised at 1 deg/s from level (— : the "
            "object held up to the stroke's steepest tilt). Changes: |coarse - fine| / |fine|."
            f" {verdict}"
        )
        context.out_dir.mkdir(parents=True, exist_ok=True)
        md = context.out_dir / "convergence.md"
        md.write_text(
            "\n".join(
                [
                    "# The draped sheet's convergence in the mesh resolution",
                    "",
                    f"Made by `{context.command}`.",
                    "",
                    table,
                    "",
                    notes,
                    "",
                ]
            )
        )
        return ExperimentReport(self.name, table, [md], notes)


def convergence_table(
    values: Mapping[str, Mapping[int, float | None]], resolutions: Sequence[int]
) -> str:
    """One row per measure: its value at each resolution and the change to the next."""
    steps = list(itertools.pairwise(resolutions))
    columns = [
        "measure",
        *(f"N = {n}" for n in resolutions),
        *(f"change {a}→{b}" for a, b in steps),
    ]
    rows = []
    for quantity, (label, _) in QUANTITIES.items():
        if quantity not in values:
            continue
        row: dict[str, Any] = {"measure": label}
        for n in resolutions:
            row[f"N = {n}"] = fmt(values[quantity].get(n), 4)
        for a, b in steps:
            change = relative_change(values[quantity].get(a), values[quantity].get(b))
            row[f"change {a}→{b}"] = "unbounded" if change is None else f"{change:.0%}"
        rows.append(row)
    return markdown_table(columns, rows)


CONVERGENCE = FabricConvergence()

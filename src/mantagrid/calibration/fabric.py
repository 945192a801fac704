"""``mantagrid fabric calibrate``: fit the draped sheet to the paper's hardware.

The **fit set** is the paper's Table II, no compensation, target reaching: the passive
sphere and puck on the edge-adjacent M2 and on the diagonal M3 (RMSE_xy, d_max, d_final:
twelve numbers). The **protocol** is one for all four rows: the interference experiment's
``target_adjacent`` / ``target_diagonal`` scenario (2x2; the active sphere on M0 tours
(0, -0.1), (0, 0), (0.1, 0), (0, 0) m from M0's centre with the closed-loop position
controller, at most 30 s; the passive object starts at its module's centre with the seed-0
placement jitter; no compensation), one seed per row. The free parameters are the draped
sheet's slack ratio, stretch stiffness, bending (on/off), elastic damping, areal density and
sheet-object friction (:data:`SPACE`), searched one at a time over a grid of candidates
(:func:`~mantagrid.calibration.fabric_search.coordinate_search`) for the least mean squared
log ratio to the paper's numbers. Every evaluated row is stored, so a run resumes.

Everything else in the paper is held out: run the experiments on the fitted sheet with
``mantagrid experiment interference --fabric-config <the file written here>``.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mantagrid
from mantagrid.calibration.fabric_search import (
    METRICS,
    Parameter,
    SearchResult,
    coordinate_search,
    fit_loss,
)
from mantagrid.configuration import validate
from mantagrid.experiments.executors import TrialExecutor
from mantagrid.experiments.reference import paper_reference
from mantagrid.experiments.runner import run_trials
from mantagrid.experiments.tables import fmt, markdown_table
from mantagrid.experiments.trials import Trial, config_digest
from mantagrid.platform.fabric.config import DrapedSheet, FabricPlatformConfig

FIT_ROWS = (
    ("target_adjacent", "sphere"),
    ("target_adjacent", "puck"),
    ("target_diagonal", "sphere"),
    ("target_diagonal", "puck"),
)
SPACE = (
    Parameter("slack_ratio", (1.1, 1.2, 1.3), "cloth per pitch (paper 1.2; range 1.1-1.3)"),
    Parameter("object_friction_scale", (0.25, 0.5, 1.0, 2.0), "sheet-object friction"),
    Parameter("young_pa", (5e3, 5e4, 5e5), "stretch stiffness"),
    Parameter("elastic2d", ("stretch", "both"), "bending stiffness off / on"),
    Parameter("areal_density_kg_m2", (0.10, 0.15, 0.25), "polyester: 100-250 g/m^2"),
    Parameter("damping", (0.001, 0.01, 0.1), "elastic damping"),
)
PROTOCOL = (
    "interference scenarios target_adjacent and target_diagonal on 2x2: the active sphere on "
    "M0 tours (0, -0.1), (0, 0), (0.1, 0), (0, 0) m from M0's centre with the closed-loop "
    "position controller (at most 30 s); the passive sphere or puck starts at the centre of "
    "M2 or M3 with the placement jitter of seeds 0 to N-1 (--seeds N; the mean of the "
    "seeds' metrics is fitted); no compensation"
)
QUICK_SPACE = (Parameter("slack_ratio", (1.2, 1.3), "cloth per pitch"),)


def paper_fit_rows() -> dict[tuple[str, str], dict[str, float]]:
    """The paper's no-compensation values of the fit rows."""
    rows = paper_reference()["interference"]["rows"]
    found = {(r["scenario"], r["object"]): r["none"] for r in rows}
    return {key: {m: float(found[key][m]) for m in METRICS} for key in FIT_ROWS}


def sheet_for(base: FabricPlatformConfig, point: Mapping[str, Any]) -> FabricPlatformConfig:
    """``base`` with its draped sheet's keys in ``point`` changed."""
    sheet = base.fabric if isinstance(base.fabric, DrapedSheet) else DrapedSheet.uncalibrated()
    updated = validate(DrapedSheet, {**sheet.model_dump(), **point}, "draped sheet")
    return base.model_copy(update={"fabric": updated})


def fit_trials(config: FabricPlatformConfig, seeds: int = 1) -> list[Trial]:
    """The four fit rows on ``config``, as interference trials, ``seeds`` placements each."""
    data = config.model_dump(mode="json")
    digest = config_digest(data)
    return [
        Trial(
            f"{digest}-{scenario}-{obj}" + (f"-s{seed}" if seed else ""),
            {"scenario": scenario, "strategy": "none", "object": obj, "fabric_config": data},
            seed,
            digest,
        )
        for seed in range(seeds)
        for scenario, obj in FIT_ROWS
    ]


def mean_rows(
    rows: Sequence[Mapping[str, Any]],
) -> dict[tuple[str, str], dict[str, Any]]:
    """Each fit row's metrics averaged over its seeds (None where every seed lost it; a
    seed that lost it counts as the largest displacement of the others)."""
    out: dict[tuple[str, str], dict[str, Any]] = {}
    for key in FIT_ROWS:
        mine = [r for r in rows if (r["scenario"], r["object"]) == key]
        row: dict[str, Any] = {"seeds": len(mine), "lost": sum(r[METRICS[0]] is None for r in mine)}
        for metric in METRICS:
            values = [r[metric] for r in mine if r[metric] is not None]
            if not values:
                row[metric] = None
                continue
            worst = max(values)
            filled = [worst if r[metric] is None else r[metric] for r in mine]
            row[metric] = sum(filled) / len(filled)
        out[key] = row
    return out


@dataclass
class FabricCalibration:
    config: FabricPlatformConfig
    search: SearchResult
    rows: dict[tuple[str, str], dict[str, Any]]
    """The fit rows measured on the fitted sheet."""
    start_rows: dict[tuple[str, str], dict[str, Any]]
    """The fit rows on the sheet the search started from."""


def calibrate_fabric(
    out_dir: Path,
    base: FabricPlatformConfig | None = None,
    space: Sequence[Parameter] = SPACE,
    sweeps: int = 1,
    jobs: int = 1,
    progress: Callable[[str], None] | None = None,
    seeds: int = 1,
    executor: TrialExecutor | None = None,
) -> FabricCalibration:
    """Search ``space`` from ``base`` (default: the paper's draped geometry before any fit);
    each point scored on the fit rows averaged over ``seeds`` placements, measured on
    ``executor`` (default: the local one with ``jobs``)."""
    from mantagrid.experiments.interference.trial import run_trial

    base = base or FabricPlatformConfig.draped_uncalibrated()
    paper = paper_fit_rows()
    measured: dict[str, dict[tuple[str, str], dict[str, Any]]] = {}

    def rows_for(point: Mapping[str, Any]) -> dict[tuple[str, str], dict[str, Any]]:
        config = sheet_for(base, point)
        digest = config_digest(config.model_dump(mode="json"))
        if digest not in measured:
            done = run_trials(
                fit_trials(config, seeds),
                run_trial,
                out_dir / "evaluations",
                jobs=jobs,
                show_progress=False,
                description="fit rows",
                executor=executor,
            )
            measured[digest] = mean_rows(done)
        return measured[digest]

    def evaluate(point: dict[str, Any]) -> float:
        return fit_loss(rows_for(point), paper)

    start = {p.name: getattr(sheet_for(base, {}).fabric, p.name) for p in space}
    result = coordinate_search(evaluate, start, space, sweeps, progress)
    return FabricCalibration(
        sheet_for(base, result.best), result, rows_for(result.best), rows_for(start)
    )


def write_calibration(
    calibration: FabricCalibration, out_dir: Path, command: str
) -> tuple[Path, Path]:
    """The fitted config (YAML, loadable by ``--config`` / ``--fabric-config``) with its
    provenance, and the report (markdown)."""
    import yaml

    paper = paper_fit_rows()
    out_dir.mkdir(parents=True, exist_ok=True)
    provenance = {
        "made_by": f"mantagrid {mantagrid.__version__} `{command}`",
        "date": dt.date.today().isoformat(),
        "fit_set": "paper Table II, no compensation: target reaching, adjacent and diagonal",
        "protocol": PROTOCOL,
        "loss": round(calibration.search.loss, 4),
        "evaluations": len(calibration.search.history),
        "fitted": calibration.search.best,
        "rows": [
            {"scenario": s, "object": o, **{m: calibration.rows[(s, o)].get(m) for m in METRICS}}
            for s, o in paper
        ],
    }
    config_path = out_dir / "fabric-calibration.yaml"
    config_path.write_text(
        yaml.safe_dump(
            {"config": calibration.config.model_dump(mode="json"), "provenance": provenance},
            sort_keys=False,
        )
    )
    report = out_dir / "calibration.md"
    report.write_text(calibration_report(calibration, command))
    return config_path, report


def _ratio(ours: float | None, paper: float) -> str:
    return "lost" if ours is None else f"{ours / paper:.2f}"


def calibration_report(calibration: FabricCalibration, command: str) -> str:
    """The fitted values, the fit rows beside the paper's, and every point evaluated."""
    paper = paper_fit_rows()
    fit_rows = []
    for key, values in paper.items():
        for label, rows in (("start", calibration.start_rows), ("fitted", calibration.rows)):
            row: dict[str, Any] = {"row": f"{key[0]} {key[1]}", "sheet": label}
            for metric in METRICS:
                ours = rows[key].get(metric)
                row[metric] = (
                    f"{fmt(ours, 4)} / {values[metric]:.3f} ({_ratio(ours, values[metric])})"
                )
            row["lost"] = f"{rows[key].get('lost', 0)}/{rows[key].get('seeds', 1)}"
            ratios = [rows[key].get(m) for m in METRICS]
            row["within 2x"] = all(
                r is not None and 0.5 <= r / values[m] <= 2.0
                for r, m in zip(ratios, METRICS, strict=True)
            )
            fit_rows.append(row)
    names = sorted({k for point, _ in calibration.search.history for k in point})
    history = [
        {**{n: point.get(n) for n in names}, "loss": f"{loss:.3f}"}
        for point, loss in calibration.search.history
    ]
    fitted = [{"parameter": k, "value": v} for k, v in calibration.search.best.items()]
    return "\n".join(
        [
            "# The draped sheet fitted to the paper's Table II (target reaching, no compensation)",
            "",
            f"Made by `{command}`. Loss: mean squared log ratio ours/paper over the 12 numbers "
            f"(0.48 = a factor of 2 on each); fitted {calibration.search.loss:.3f}.",
            "",
            "## Fitted values",
            "",
            markdown_table(["parameter", "value"], fitted),
            "",
            "## The fit rows: ours / paper (ratio)",
            "",
            markdown_table(["row", "sheet", *METRICS, "lost", "within 2x"], fit_rows),
            "",
            "## Every point evaluated",
            "",
            markdown_table([*names, "loss"], history),
            "",
        ]
    )

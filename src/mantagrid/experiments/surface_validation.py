"""Validation of the surface backend against the fabric backend: the same scenarios on both.

Suites (2x2, the geometry the shipped parameters were calibrated on):

- ``passing``: every catalogue object from the centre of M0 to the centre of M1 (across a
  vertical boundary) and of M2 (across a horizontal one), in closed-loop and timed passing;
  the outcome compared is the module the object ends in (``off`` when it left the platform).
- ``reach``: the target-reaching task (M0 to M3, closed loop) for every object: success,
  final error, time.
- ``interference``: the paper's four 2x2 interference scenarios without compensation, with
  the sphere and the puck passive: the passive object's RMSE_xy.

Every trial is one row (``backend`` = fabric or surface) and records its wall time, so the
suite also measures the speed-up. ``mantagrid surface validate`` runs it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.experiments import interference, target_reaching
from mantagrid.experiments.base import (
    ExperimentOptions,
    ExperimentReport,
    Trial,
    fmt,
    mean,
    run_trials,
    write_table,
)
from mantagrid.experiments.simulate import leg_summary, simulate_reach_sequence
from mantagrid.layout import Layout
from mantagrid.runtime.reach import ReachConfig

NAME = "surface-validation"
GRID = "2x2"
BACKENDS = ("fabric", "surface")
OBJECTS = ("sphere", "egg", "apple", "dice", "cube", "puck", "cylinder")
PASS_DESTINATIONS = (1, 2)
PASS_MODES = ("closed-loop", "timed")
INTERFERENCE_SCENARIOS = (
    "target_adjacent",
    "target_diagonal",
    "passing_perpendicular",
    "passing_opposite",
)
INTERFERENCE_OBJECTS = ("sphere", "puck")
ERROR_AGREEMENT_M = 0.01
PASSING_AGREEMENT_TARGET = 0.9


def cases(options: ExperimentOptions) -> list[tuple[str, dict[str, Any]]]:
    """(case name, params) of every scenario, backend-independent."""
    out: list[tuple[str, dict[str, Any]]] = []
    objects = ("sphere", "puck") if options.quick else OBJECTS
    modes = ("closed-loop",) if options.quick else PASS_MODES
    destinations = (1,) if options.quick else PASS_DESTINATIONS
    for mode in modes:
        for dst in destinations:
            for obj in objects:
                out.append(
                    (
                        f"pass-{mode}-M0-M{dst}-{obj}",
                        {"suite": "passing", "mode": mode, "dst": dst, "object": obj},
                    )
                )
    for obj in ("sphere",) if options.quick else OBJECTS:
        out.append((f"reach-{obj}", {"suite": "reach", "object": obj}))
    scenarios = INTERFERENCE_SCENARIOS[:1] if options.quick else INTERFERENCE_SCENARIOS
    for scenario in scenarios:
        for obj in ("sphere",) if options.quick else INTERFERENCE_OBJECTS:
            out.append(
                (
                    f"interference-{scenario}-{obj}",
                    {"suite": "interference", "scenario": scenario, "object": obj},
                )
            )
    return out


def trials(options: ExperimentOptions) -> list[Trial]:
    return [
        Trial(
            f"{backend}-{case}",
            {**params, "case": case, "backend": backend},
            0,
            _definition(params),
        )
        for case, params in cases(options)
        for backend in BACKENDS
    ]


def _definition(params: Mapping[str, Any]) -> str:
    """Interference cases change with their scenario (stored rows of an older one rerun)."""
    if params["suite"] != "interference":
        return ""
    scenario = interference.SCENARIOS[params["scenario"]]
    return interference.definition(scenario, interference.STRATEGY_CHOICES["none"])


def _run_passing(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    layout = Layout.from_grid(GRID)
    dst = int(trial.params["dst"])
    run = simulate_reach_sequence(
        grid=GRID,
        object_name=trial.params["object"],
        start=layout.module_center(0),
        targets=[layout.module_center(dst)],
        config=ReachConfig(mode=trial.params["mode"]),
        seed=trial.seed,
        runs_dir=runs_dir,
        name=f"{NAME}-{trial.key}",
        backend=trial.params["backend"],
    )
    summary = leg_summary(run.results, 1)
    final = run.track[-1, 1:] if run.track.shape[0] else None
    module = None if final is None else layout.module_at(float(final[0]), float(final[1]))
    lost = summary["outcome"] in ("lost",) or module is None
    return {
        **summary,
        "final_module": "off" if lost else f"M{module}",
        "run_dir": str(run.run_dir),
    }


def _run_reach(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    inner = Trial(
        trial.key,
        {
            "grid": GRID,
            "mode": "closed-loop",
            "object": trial.params["object"],
            "backend": trial.params["backend"],
        },
        trial.seed,
    )
    row = target_reaching.run_trial(inner, runs_dir)
    return {k: row[k] for k in ("success", "outcome", "final_error_m", "time_s", "run_dir")}


def _run_interference(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    inner = Trial(
        trial.key,
        {
            "scenario": trial.params["scenario"],
            "object": trial.params["object"],
            "strategy": "none",
            "backend": trial.params["backend"],
        },
        trial.seed,
    )
    row = interference.run_trial(inner, runs_dir)
    return {k: row[k] for k in ("rmse", "d_max", "d_final", "lost", "run_dir")}


SUITES: dict[str, Callable[[Trial, Path], dict[str, Any]]] = {
    "passing": _run_passing,
    "reach": _run_reach,
    "interference": _run_interference,
}


def run_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    start = time.perf_counter()
    row = SUITES[trial.params["suite"]](trial, runs_dir)
    return {**trial.params, **row, "wall_s": round(time.perf_counter() - start, 2)}


# ------------------------------------------------------------------------------ analysis
def pairs(rows: Sequence[Mapping[str, Any]], suite: str) -> list[tuple[Mapping[str, Any], ...]]:
    """(fabric row, surface row) per case of ``suite`` (cases with both backends only)."""
    by_case: dict[str, dict[str, Mapping[str, Any]]] = {}
    for row in rows:
        if row["suite"] == suite:
            by_case.setdefault(row["case"], {})[row["backend"]] = row
    return [
        (entry["fabric"], entry["surface"])
        for entry in by_case.values()
        if "fabric" in entry and "surface" in entry
    ]


def passing_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    return [
        {
            "mode": f["mode"],
            "pass": f"M0->M{f['dst']}",
            "object": f["object"],
            "fabric": f"{f['final_module']} ({f['outcome']})",
            "surface": f"{s['final_module']} ({s['outcome']})",
            "agree": f["final_module"] == s["final_module"],
        }
        for f, s in pairs(rows, "passing")
    ]


def reach_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for f, s in pairs(rows, "reach"):
        both = bool(f["success"] and s["success"])
        delta = abs(f["final_error_m"] - s["final_error_m"]) if both else None
        out.append(
            {
                "object": f["object"],
                "fabric": f"{f['outcome']}, {fmt(f['final_error_m'])} m, {fmt(f['time_s'])} s",
                "surface": f"{s['outcome']}, {fmt(s['final_error_m'])} m, {fmt(s['time_s'])} s",
                "both_reached": both,
                "error_difference_m": delta,
                "agree_1cm": None if delta is None else delta <= ERROR_AGREEMENT_M,
            }
        )
    return out


def interference_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for f, s in pairs(rows, "interference"):
        ratio = s["rmse"] / f["rmse"] if f["rmse"] else None
        out.append(
            {
                "scenario": f["scenario"],
                "passive": f["object"],
                "fabric_rmse_m": f["rmse"],
                "surface_rmse_m": s["rmse"],
                "ratio": ratio,
                "fabric_lost": f["lost"],
                "surface_lost": s["lost"],
            }
        )
    return out


def speed(rows: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    walls = {b: sum(r["wall_s"] for r in rows if r["backend"] == b) for b in BACKENDS}
    return {**walls, "speed_up": walls["fabric"] / walls["surface"] if walls["surface"] else 0.0}


def comparison(rows: Sequence[Mapping[str, Any]]) -> str:
    passing = passing_table(rows)
    reach = reach_table(rows)
    inter = interference_table(rows)
    lines = []
    if passing:
        agree = sum(r["agree"] for r in passing)
        rate = agree / len(passing)
        verdict = "meets" if rate >= PASSING_AGREEMENT_TARGET else "misses"
        lines.append(
            f"Passing outcomes (final module) agree in {agree} of {len(passing)} cases "
            f"({100 * rate:.0f}%; the target is 90%: {verdict} it)."
        )
        wrong = [f"{r['mode']} {r['pass']} {r['object']}" for r in passing if not r["agree"]]
        if wrong:
            lines.append("Disagreements: " + "; ".join(wrong) + ".")
    if reach:
        both = [r for r in reach if r["both_reached"]]
        close = [r for r in both if r["agree_1cm"]]
        success_agree = sum(
            1 for f, s in pairs(rows, "reach") if bool(f["success"]) == bool(s["success"])
        )
        deltas = [r["error_difference_m"] for r in both]
        lines.append(
            f"Target reaching: success agrees in {success_agree} of {len(reach)} objects; both "
            f"reached in {len(both)}, final errors within 1 cm in {len(close)} of those"
            + (f" (mean difference {100 * float(np.mean(deltas)):.1f} cm)." if deltas else ".")
        )
    if inter:
        ratios = [r["ratio"] for r in inter if r["ratio"] is not None]
        lost_agree = sum(bool(r["fabric_lost"]) == bool(r["surface_lost"]) for r in inter)
        if ratios:
            lines.append(
                f"Interference (no compensation): passive RMSE_xy surface / fabric, median "
                f"{float(np.median(ratios)):.2f} (range {min(ratios):.2f} to {max(ratios):.2f}); "
                f"'lost' agrees in {lost_agree} of {len(inter)} cases."
            )
    walls = speed(rows)
    lines.append(
        f"Wall time of the suite: fabric {walls['fabric']:.0f} s, surface {walls['surface']:.0f} s "
        f"({walls['speed_up']:.0f}x faster)."
    )
    return " ".join(lines)


def _figure(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    from mantagrid.plotting import figure_grid, save_figure

    fig, axes = figure_grid(1, 3, (15.0, 4.6))
    # passing: one cell per case, green = same final module
    passing = passing_table(rows)
    ax = axes[0][0]
    columns = sorted({(r["mode"], r["pass"]) for r in passing})
    objects = [o for o in OBJECTS if any(r["object"] == o for r in passing)]
    grid = np.full((len(objects), len(columns)), np.nan)
    for r in passing:
        i, j = objects.index(r["object"]), columns.index((r["mode"], r["pass"]))
        grid[i, j] = 1.0 if r["agree"] else 0.0
        ax.text(
            j,
            i,
            f"{r['fabric'].split(' ')[0]} / {r['surface'].split(' ')[0]}",
            ha="center",
            va="center",
            fontsize=7,
        )
    ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(range(len(columns)), [f"{m}\n{p}" for m, p in columns], fontsize=7)
    ax.set_yticks(range(len(objects)), objects, fontsize=8)
    ax.set_title("passing: final module, fabric / surface", fontsize=9)
    # reach: final errors side by side
    ax = axes[0][1]
    reach = pairs(rows, "reach")
    x = np.arange(len(reach))
    cap_cm = 8.0
    for offset, index, label in ((-0.2, 0, "fabric"), (0.2, 1, "surface")):
        values = [min(cap_cm, 100 * pair[index]["final_error_m"]) for pair in reach]
        bars = ax.bar(x + offset, values, 0.4, label=label)
        for bar, pair in zip(bars, reach, strict=True):
            if not pair[index]["success"]:
                bar.set_hatch("//")
                ax.text(
                    bar.get_x() + bar.get_width() / 2,
                    bar.get_height() + 0.1,
                    pair[index]["outcome"],
                    ha="center",
                    fontsize=6,
                    rotation=90,
                )
    ax.set_ylim(0, cap_cm + 1.5)
    ax.axhline(3.0, color="red", linestyle="--", linewidth=0.8)
    ax.set_xticks(x, [pair[0]["object"] for pair in reach], fontsize=8)
    ax.set_ylabel(f"final error (cm, capped at {cap_cm:g}); hatched: not reached")
    ax.set_title("target reaching M0 -> M3 (closed loop)", fontsize=9)
    ax.legend(fontsize=8)
    # interference: RMSE scatter
    ax = axes[0][2]
    inter = interference_table(rows)
    for r in inter:
        ax.plot(100 * r["fabric_rmse_m"], 100 * r["surface_rmse_m"], "o")
        ax.annotate(
            f"{r['scenario'].replace('passing_', 'pass ').replace('target_', 'reach ')}, "
            f"{r['passive']}",
            (100 * r["fabric_rmse_m"], 100 * r["surface_rmse_m"]),
            fontsize=6,
        )
    values = [100 * v for r in inter for v in (r["fabric_rmse_m"], r["surface_rmse_m"])]
    if values:
        top = max(values) * 1.15
        ax.plot([0, top], [0, top], "k--", linewidth=0.8)
        ax.set_xlim(0, top)
        ax.set_ylim(0, top)
    ax.set_xlabel("fabric passive RMSE_xy (cm)")
    ax.set_ylabel("surface passive RMSE_xy (cm)")
    ax.set_title("interference without compensation", fontsize=9)
    return save_figure(fig, path, dpi=130)


def run(options: ExperimentOptions) -> ExperimentReport:
    out_dir = options.out_dir
    rows = run_trials(
        trials(options),
        run_trial,
        out_dir,
        jobs=options.jobs,
        show_progress=options.show_progress,
        description=NAME,
    )
    command = f"mantagrid surface validate{' --quick' if options.quick else ''}"
    files: list[Path] = []
    tables = []
    for name, title, build in (
        ("passing", "Passing: the module each object ends in", passing_table),
        ("reach", "Target reaching M0 -> M3, closed loop", reach_table),
        ("interference", "Interference without compensation: passive RMSE_xy", interference_table),
    ):
        table_rows = build(rows)
        if not table_rows:
            continue
        md, csv_path, table = write_table(
            out_dir, name, list(table_rows[0]), table_rows, title=title, command=command
        )
        files += [md, csv_path]
        tables.append(f"### {title}\n\n{table}")
    text = comparison(rows)
    summary_md = out_dir / "summary.md"
    summary_md.write_text(
        f"# Surface backend beside the fabric backend\n\nMade by `{command}`.\n\n{text}\n"
    )
    files += [summary_md, _figure(rows, out_dir / "surface-validation.png")]
    return ExperimentReport(NAME, "\n\n".join(tables), files, text)


def finite_or_none(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


__all__ = ["NAME", "mean", "run", "run_trial", "trials"]

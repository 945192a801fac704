"""The interference figures: paper-style bars, attenuation with distance, 3x3."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.experiments.interference.metrics import group_rows, strategy_order
from mantagrid.experiments.interference.scenarios import PASSIVE_OBJECTS, SCENARIOS

_COLOURS = {
    "none": "#c0392b",
    "stabilise": "#2e86c1",
    "mirror": "#2e86c1",
    "full-mirror": "#2e86c1",
    "half-mirror": "#85c1e9",
    "level": "#27ae60",
    "level-r2": "#145a32",
    "level-r2c": "#8e44ad",
}
_FLOOR_M = 1e-4
"""Bars are drawn on a log scale from 0.1 mm."""
_METRICS = (("rmse", "RMSE$_{xy}$"), ("d_max", "$d_{max}$"), ("d_final", "$d_{final}$"))


def bars_figure(
    rows: Sequence[Mapping[str, Any]],
    summary: Sequence[Mapping[str, Any]],
    scenarios: Sequence[str],
    path: Path,
    title: str,
) -> Path | None:
    """Paper-style grouped bars: a panel per (scenario, object), bars per strategy, the
    three metrics side by side, ±1 sd over repeats; red crosses where an object was lost."""
    present = [s for s in scenarios if any(r["scenario"] == s for r in summary)]
    objects = [o for o in PASSIVE_OBJECTS if any(r["object"] == o for r in summary)]
    if not present or not objects:
        return None

    from mantagrid.plotting import figure_grid, save_figure

    fig, axes = figure_grid(len(present), len(objects), (4.6 * len(objects), 3.0 * len(present)))
    for i, key in enumerate(present):
        for j, obj in enumerate(objects):
            ax = axes[i][j]
            labels = [s["strategy"] for s in summary if s["scenario"] == key and s["object"] == obj]
            width = 0.8 / max(1, len(labels))
            for k, label in enumerate(labels):
                group = [r["passive"][0] for r in group_rows(rows, key, obj, label)]
                for m, (metric, _) in enumerate(_METRICS):
                    values = [g[metric] for g in group if g[metric] is not None]
                    x = m + (k - (len(labels) - 1) / 2) * width
                    height = max(_FLOOR_M, float(np.mean(values))) if values else _FLOOR_M
                    sd = float(np.std(values)) if len(values) > 1 else 0.0
                    ax.bar(
                        x,
                        height,
                        width,
                        yerr=[[min(sd, height - _FLOOR_M)], [sd]],
                        color=_COLOURS.get(label, "grey"),
                        label=label if m == 0 else None,
                        capsize=2,
                    )
                    if not values:  # off the platform in every repeat: no numbers
                        ax.plot(x, 0.5, "X", color="red", markersize=9)
                    elif any(g["lost"] for g in group):
                        ax.plot(x, (height + sd) * 1.4, "x", color="red", markersize=7)
            ax.set_xticks(range(len(_METRICS)), [name for _, name in _METRICS])
            ax.set_yscale("log")
            ax.set_ylim(_FLOOR_M, 2.0)
            ax.set_ylabel("displacement (m)")
            ax.set_title(f"{key.replace('_', ' ')}: {obj}", fontsize=9)
            ax.legend(fontsize=7, frameon=False)
    fig.suptitle(
        title + "\n(x: the object left its module in a repeat; X: off the platform in all)",
        fontsize=9,
    )
    return save_figure(fig, path, dpi=130)


def attenuation_figure(beyond: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Passive displacement against the distance from the active module (1x4), one row of
    panels per disturbance; X at the top: off the platform."""
    rows = [b for b in beyond if b["scenario"].startswith("attenuation")]
    keys = [k for k in SCENARIOS if any(r["scenario"] == k for r in rows)]
    if not keys:
        return None

    from mantagrid.plotting import figure_grid, save_figure

    fig, axes = figure_grid(len(keys), 2, (9.0, 3.2 * len(keys)))
    for i, key in enumerate(keys):
        scoped = [r for r in rows if r["scenario"] == key]
        for label in sorted({r["strategy"] for r in scoped}, key=strategy_order):
            line = sorted(
                (r for r in scoped if r["strategy"] == label), key=lambda r: r["distance"]
            )
            xs = [r["distance"] for r in line]
            colour = _COLOURS.get(label, "grey")
            for ax, metric in zip(axes[i], ("rmse", "d_max"), strict=True):
                ys = [np.nan if r[metric] is None else max(_FLOOR_M, r[metric]) for r in line]
                ax.plot(xs, ys, "o-", color=colour, label=label)
                for x, r in zip(xs, line, strict=True):
                    if r[metric] is None:
                        ax.plot(x, 1.0, "X", color=colour, markersize=9)
        for ax, metric in zip(axes[i], ("RMSE$_{xy}$ (m)", "$d_{max}$ (m)"), strict=True):
            ax.set_xlabel("modules from the active module M0")
            ax.set_ylabel(metric)
            ax.set_yscale("log")
            ax.set_ylim(_FLOOR_M, 2.0)
            ax.set_xticks([1, 2, 3])
            ax.set_title(key.replace("_", " "), fontsize=9)
            ax.legend(fontsize=7, frameon=False)
    fig.suptitle("Interference against distance on 1x4 (X: off the platform)", fontsize=10)
    return save_figure(fig, path, dpi=130)


def grid3_figure(beyond: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    rows = [b for b in beyond if b["scenario"].startswith("3x3")]
    if not rows:
        return None

    from mantagrid.plotting import figure_grid, save_figure

    keys = [k for k in SCENARIOS if any(r["scenario"] == k for r in rows)]
    labels = sorted({r["strategy"] for r in rows}, key=strategy_order)
    fig, axes = figure_grid(1, 1, (8.0, 3.2))
    ax = axes[0][0]
    width = 0.8 / len(labels)
    for k, label in enumerate(labels):
        for i, key in enumerate(keys):
            row = next((r for r in rows if r["scenario"] == key and r["strategy"] == label), None)
            value = row["rmse"] if row and row["rmse"] is not None else _FLOOR_M
            ax.bar(
                i + (k - (len(labels) - 1) / 2) * width,
                value,
                width,
                color=_COLOURS.get(label, "grey"),
                label=label if i == 0 else None,
            )
    ax.set_xticks(
        range(len(keys)),
        [
            k.replace("3x3_from_", "active ").replace("3x3_", "active ").replace("_", "\n", 1)
            for k in keys
        ],
        fontsize=7,
    )
    ax.set_yscale("log")
    ax.set_ylabel("RMSE$_{xy}$ of the sphere on M4 (m)")
    ax.set_title("3x3: passive sphere on the centre module", fontsize=10)
    ax.legend(fontsize=7, frameon=False)
    return save_figure(fig, path, dpi=130)

"""The validation figure: passing agreement, reach errors, interference RMSE."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.experiments.surface_validation.analysis import (
    interference_table,
    pairs,
    passing_table,
)
from mantagrid.experiments.surface_validation.cases import OBJECTS


def validation_figure(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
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

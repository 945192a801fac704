"""The fabric studies' figures."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


def response_figure(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """RMSE_xy against amplitude, one panel per object, one line per sheet (log scale)."""
    from mantagrid.plotting import figure_grid, save_figure

    objects = sorted({str(r["object"]) for r in rows})
    fig, axes = figure_grid(1, len(objects), (4.2 * len(objects), 3.4))
    for ax, obj in zip(axes[0], objects, strict=True):
        for label in sorted({str(r["label"]) for r in rows if r["object"] == obj}):
            line = sorted(
                (r for r in rows if r["object"] == obj and r["label"] == label),
                key=lambda r: float(r["amplitude_m"]),
            )
            xs = [float(r["amplitude_m"]) for r in line]
            ys = [max(float(r["rmse"]), 1e-4) for r in line]
            ax.plot(xs, ys, marker="o", linewidth=1.2, label=label)
            for x, y, r in zip(xs, ys, line, strict=True):
                if r["left_module"]:
                    ax.plot([x], [y], marker="x", color="black", markersize=8)
        ax.set_yscale("log")
        ax.set_xlabel("amplitude a of M0's tilt (m)")
        ax.set_ylabel("passive RMSE_xy on M2 (m)")
        ax.set_title(f"{obj} (x: left M2)", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, frameon=False)
    return save_figure(fig, path, dpi=130)

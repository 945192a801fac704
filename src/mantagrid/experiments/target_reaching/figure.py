"""The target-reaching figure: one panel per (grid, mode), every object's track."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def target_reaching_figure(rows: list[dict[str, Any]], path: Path) -> Path:
    """One panel per (grid, mode): every object's track, start, target and threshold."""
    from matplotlib import colormaps
    from matplotlib.patches import Circle

    from mantagrid.layout import Layout
    from mantagrid.plotting import draw_layout, figure_grid, save_figure

    groups = sorted({(r["grid"], r["mode"]) for r in rows})
    fig, axes = figure_grid(1, len(groups), (4.2 * len(groups), 4.4))
    colours = colormaps["tab10"]
    for ax, (grid, mode) in zip(axes[0], groups, strict=True):
        layout = Layout.from_grid(grid)
        draw_layout(ax, layout)
        for i, row in enumerate(r for r in rows if r["grid"] == grid and r["mode"] == mode):
            track = row["track"]
            colour = colours(i % 10)
            if track:
                xs, ys = zip(*track, strict=True)
                style = "-" if row["success"] else ":"
                ax.plot(xs, ys, style, color=colour, linewidth=1.2, label=row["object"])
            ax.plot(*row["start"], "o", color=colour, markersize=4)
        target = next(r["target"] for r in rows if r["grid"] == grid)
        ax.plot(*target, "*", color="red", markersize=10, markeredgecolor="black")
        ax.add_patch(Circle(target, 0.03, fill=False, edgecolor="red", linestyle="--"))
        half_w, half_h = layout.width_m / 2 + 0.12, layout.height_m / 2 + 0.12
        ax.set_xlim(-half_w, half_w)
        ax.set_ylim(-half_h, half_h)
        ax.set_aspect("equal")
        ax.set_title(f"{grid}, {mode} (dotted: not reached)", fontsize=9)
        ax.legend(fontsize=6, loc="lower left", frameon=False)
    return save_figure(fig, path, dpi=130)

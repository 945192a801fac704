"""The directional figure: every object's squares, one colour per direction."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mantagrid.layout import Layout

COLOURS = {"center": "tab:blue", "left": "tab:purple", "right": "tab:orange"}


def directional_figure(rows: list[dict[str, Any]], objects: tuple[str, ...], path: Path) -> Path:
    from mantagrid.plotting import draw_layout, figure_grid, save_figure

    layout = Layout.from_grid("2x2")
    shown = [o for o in objects if any(r["object"] == o for r in rows)]
    fig, axes = figure_grid(1, len(shown), (3.8 * len(shown), 3.9))
    for ax, obj in zip(axes[0], shown, strict=True):
        draw_layout(ax, layout)
        for row in (r for r in rows if r["object"] == obj):
            if row["track"]:
                xs, ys = zip(*row["track"], strict=True)
                ax.plot(
                    xs,
                    ys,
                    color=COLOURS[row["direction"]],
                    linewidth=1.0,
                    label=f"{row['direction']} ({row['square_side_m'] or 0:.2f} m)",
                )
        ax.set_xlim(-0.62, 0.62)
        ax.set_ylim(-0.62, 0.62)
        ax.set_aspect("equal")
        ax.set_title(f"{obj}: center / left (small) / right (large)", fontsize=8)
        ax.legend(fontsize=6, loc="lower left", frameon=False)
    return save_figure(fig, path, dpi=130)

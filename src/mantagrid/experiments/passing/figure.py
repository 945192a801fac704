"""The passing figure: every trial's two legs, per object."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mantagrid.layout import Layout


def passing_figure(rows: list[dict[str, Any]], objects: tuple[str, ...], path: Path) -> Path:
    from matplotlib import colormaps

    from mantagrid.plotting import draw_layout, figure_grid, save_figure

    shown = [o for o in objects if any(r["object"] == o for r in rows)]
    cols = min(3, len(shown))
    nrows = (len(shown) + cols - 1) // cols
    fig, axes = figure_grid(nrows, cols, (3.4 * cols, 3.4 * nrows))
    layout = Layout.from_grid(rows[0]["grid"])
    colours = colormaps["tab10"]
    for ax in axes.flat[len(shown) :]:
        ax.axis("off")
    for ax, obj in zip(axes.flat, shown, strict=False):
        draw_layout(ax, layout)
        for k, row in enumerate(r for r in rows if r["object"] == obj):
            for leg, style in ((0, "-"), (1, "--")):
                pts = row["legs"][leg]
                if pts:
                    xs, ys = zip(*pts, strict=True)
                    ax.plot(xs, ys, style, color=colours(k), linewidth=1.0)
        half = layout.width_m / 2 + 0.12
        ax.set_xlim(-half, half)
        ax.set_ylim(-layout.height_m / 2 - 0.12, layout.height_m / 2 + 0.12)
        ax.set_aspect("equal")
        ax.set_title(f"{obj} (solid M0→M2, dashed back)", fontsize=8)
    return save_figure(fig, path, dpi=130)

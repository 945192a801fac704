"""The calibration's figure: fabric beside surface (pure plotting of a finished fit)."""

from __future__ import annotations

from typing import Any

import numpy as np

from mantagrid.calibration.surface import Calibration
from mantagrid.layout import Layout


def calibration_figure(calibration: Calibration, layout: Layout, path: Any) -> Any:
    """Fabric beside surface: cross-sections of three shapes and the object paths."""
    from mantagrid.plotting import figure_grid, save_figure
    from mantagrid.surface.shape import SurfaceShape

    shape = SurfaceShape(layout, calibration.params)
    n_shapes = min(3, len(calibration.samples))
    fig, axes = figure_grid(1, n_shapes + 1, (4.2 * (n_shapes + 1), 3.6))
    y_line = layout.module_center(0)[1]
    for ax, sample in zip(axes[0], calibration.samples[:n_shapes], strict=False):
        pts = sample.points
        near = np.abs(pts[:, 1] - y_line) < 1e-3 + 0.02
        order = np.argsort(pts[near, 0])
        ax.plot(pts[near, 0][order], 100 * pts[near, 2][order], "o", ms=4, label="fabric")
        xs = np.linspace(pts[:, 0].min(), pts[:, 0].max(), 300)
        z, on = shape.height(xs, np.full_like(xs, y_line), sample.actuator_heights)
        ax.plot(xs[on], 100 * z[on], "-", label="surface")
        ax.set_title(f"{sample.label} (y = {y_line:+.2f} m)")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("height (cm)")
        ax.legend(loc="best", fontsize=8)
    ax = axes[0][n_shapes]
    for trajectory in calibration.trajectories:
        (line,) = ax.plot(
            trajectory.fabric_track[:, 0],
            trajectory.fabric_track[:, 1],
            "-",
            lw=1.5,
            label=f"{trajectory.object_name}",
        )
        ax.plot(
            trajectory.surface_track[:, 0],
            trajectory.surface_track[:, 1],
            "--",
            lw=1.2,
            color=line.get_color(),
        )
    ax.set_title("tilt ramp: x(t), fabric (solid) vs surface (dashed)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("x (m)")
    if calibration.trajectories:
        ax.legend(loc="best", fontsize=7)
    else:
        ax.text(
            0.5, 0.5, "no object paths fitted", ha="center", va="center", transform=ax.transAxes
        )
    return save_figure(fig, path)

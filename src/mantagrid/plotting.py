"""Figures of a run: the top view of the platform with object tracks, actuator heights.

Figures are drawn on a :class:`matplotlib.figure.Figure` with the Agg canvas directly, so
nothing here touches pyplot's global state or the process-wide matplotlib backend (safe in
headless runs and inside notebooks alike), and nothing is drawn or configured at import.

A figure is drawn in bounded time whatever the grid and the run's length: tracks and time
series are thinned to at most :data:`MAX_LINE_POINTS` points (:func:`decimate`, the first and
last kept), the modules are one face and one set of grid lines (not a patch per module), and
the actuator figure draws at most :data:`MAX_ACTUATOR_LINES` lines (beyond that: the ones that
travelled furthest, over the band of all actuators' heights).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mantagrid.errors import RunFolderError
from mantagrid.layout import Layout

DPI = 150

_MODULE_FACE = "#eef1f6"
_MODULE_EDGE = "#9aa3b0"
_ACTUATOR = "#3b3f46"
_LABEL = "#5a616b"
_FABRIC = "#7a818c"
_BAND = "#d5d9e0"

MAX_LINE_POINTS = 2000
"""Most points drawn of one track or one actuator's heights (a figure is ~1000 px wide)."""
MAX_ACTUATOR_LINES = 16
"""Most actuators drawn as lines (each with its legend entry) in the actuator figure."""


def decimate(n: int, max_points: int = MAX_LINE_POINTS) -> NDArray[np.intp]:
    """Indices of at most ``max_points`` evenly spread samples of ``n``, ascending, the first
    and the last always among them (all ``n`` when they fit)."""
    if max_points < 2:
        raise RunFolderError(f"max_points must be at least 2, got {max_points}")
    if n <= max_points:
        return np.arange(n, dtype=np.intp)
    return np.unique(np.rint(np.linspace(0, n - 1, max_points)).astype(np.intp))


def _xy_array(value: ArrayLike, what: str) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise RunFolderError(f"{what} must be numbers, an array of shape (N, 2)") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise RunFolderError(f"{what} must have shape (N, 2), got {arr.shape}")
    return arr


def _point(value: ArrayLike, what: str) -> tuple[float, float]:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise RunFolderError(f"{what} must be an (x, y) pair of numbers") from None
    if arr.size < 2:
        raise RunFolderError(f"{what} must be an (x, y) pair, got {arr.size} value(s)")
    return (float(arr[0]), float(arr[1]))


def _new_figure(figsize: tuple[float, float]) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Any, path: str | os.PathLike[str]) -> Path:
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(target, dpi=DPI, format="png", bbox_inches="tight", pad_inches=0.05)
    except OSError as err:
        raise RunFolderError(f"cannot write figure {target}: {err.strerror or err}") from None
    finally:
        fig.clear()
    return target


def figure_grid(nrows: int, ncols: int, figsize: tuple[float, float]) -> tuple[Any, Any]:
    """A figure of ``nrows x ncols`` axes (always a 2-D array) on an Agg canvas, no pyplot."""
    fig = _new_figure(figsize)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: int = DPI) -> Path:
    """Lay out and write ``fig`` as a PNG; :class:`RunFolderError` if it cannot be written."""
    target = Path(path)
    try:
        fig.tight_layout()
        target.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(target, dpi=dpi, format="png")
    except OSError as err:
        raise RunFolderError(f"cannot write figure {target}: {err.strerror or err}") from None
    finally:
        fig.clear()
    return target


def _colours(names: Sequence[str]) -> dict[str, Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10" if len(names) <= 10 else "tab20"]
    n = cmap.N
    return {name: cmap(i % n) for i, name in enumerate(names)}


def _paper_style(ax: Any) -> None:
    ax.grid(False)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    ax.tick_params(direction="out", length=3, labelsize=8)


def draw_layout(ax: Any, layout: Layout, fabric_margin_m: float = 0.1) -> None:
    """Draw the modules, actuators (labelled on small grids) and the fabric edge on ``ax``.

    The modules are one face and the grid lines between them (a few artists on any grid)."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Rectangle

    half_w = layout.width_m / 2
    half_h = layout.height_m / 2
    many = layout.n_modules > 64
    font = 6 if many else 7
    pitch = layout.pitch_m
    ax.add_patch(
        Rectangle(
            (-half_w, -half_h),
            layout.width_m,
            layout.height_m,
            facecolor=_MODULE_FACE,
            edgecolor="none",
            zorder=0,
        )
    )
    xs = -half_w + pitch * np.arange(layout.cols + 1)
    ys = -half_h + pitch * np.arange(layout.rows + 1)
    lines = [[(x, -half_h), (x, half_h)] for x in xs] + [[(-half_w, y), (half_w, y)] for y in ys]
    ax.add_collection(
        LineCollection(lines, colors=_MODULE_EDGE, linewidths=0.6, zorder=0), autolim=False
    )
    if not many:
        for m in range(layout.n_modules):
            cx, cy = layout.module_center(m)
            ax.text(cx, cy, f"M{m}", ha="center", va="center", fontsize=font + 1, color=_LABEL)
    ax.add_patch(
        Rectangle(
            (-half_w - fabric_margin_m, -half_h - fabric_margin_m),
            layout.width_m + 2 * fabric_margin_m,
            layout.height_m + 2 * fabric_margin_m,
            fill=False,
            edgecolor=_FABRIC,
            linestyle=(0, (4, 3)),
            linewidth=0.8,
            zorder=1,
        )
    )
    act = layout.actuator_positions
    ax.scatter(act[:, 0], act[:, 1], s=10, color=_ACTUATOR, zorder=3, linewidths=0)
    if not many:
        offset = 0.04 * pitch
        for a in range(layout.n_actuators):
            x, y = act[a]
            ax.text(
                x + offset,
                y + offset,
                f"A{a}",
                ha="left",
                va="bottom",
                fontsize=font - 1,
                color=_LABEL,
                zorder=3,
            )


_Point = tuple[float, float]


def _finite_rows(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rows of an (N, 2) track whose x and y are both finite (dropouts removed)."""
    return arr[np.all(np.isfinite(arr), axis=1)]


@dataclass(frozen=True)
class _TopViewItems:
    """What a top view draws, checked: tracks, start and end points, targets (by object)."""

    tracks: dict[str, NDArray[np.float64]]
    starts: dict[str, _Point]
    ends: dict[str, _Point]
    targets: dict[str, _Point]

    @classmethod
    def build(
        cls,
        tracks: Mapping[str, ArrayLike],
        starts: Mapping[str, ArrayLike] | None,
        ends: Mapping[str, ArrayLike] | None,
        targets: Mapping[str, ArrayLike] | None,
    ) -> _TopViewItems:
        """Starts and ends default to the first and last finite point of each track."""
        track_arrays = {name: _xy_array(xy, f"track {name!r}") for name, xy in tracks.items()}
        start_pts: dict[str, _Point] = {}
        end_pts: dict[str, _Point] = {}
        for name, arr in track_arrays.items():
            finite = _finite_rows(arr)
            if finite.shape[0]:
                start_pts[name] = (float(finite[0, 0]), float(finite[0, 1]))
                end_pts[name] = (float(finite[-1, 0]), float(finite[-1, 1]))
        if starts is not None:
            start_pts = {name: _point(xy, f"start of {name!r}") for name, xy in starts.items()}
        if ends is not None:
            end_pts = {name: _point(xy, f"end of {name!r}") for name, xy in ends.items()}
        target_pts = {
            name: _point(xy, f"target of {name!r}") for name, xy in (targets or {}).items()
        }
        return cls(track_arrays, start_pts, end_pts, target_pts)

    def names(self) -> list[str]:
        """Every object named anywhere, in first-seen order (tracks, starts, ends, targets)."""
        names: list[str] = []
        for group in (self.tracks, self.starts, self.ends, self.targets):
            names.extend(name for name in group if name not in names)
        return names


def _check_top_view_sizes(fabric_margin_m: float, threshold_m: float | None) -> None:
    if not (math.isfinite(fabric_margin_m) and fabric_margin_m >= 0):
        raise RunFolderError(f"fabric_margin_m must be >= 0, got {fabric_margin_m!r}")
    if threshold_m is not None and not (math.isfinite(threshold_m) and threshold_m > 0):
        raise RunFolderError(f"threshold_m must be a positive distance, got {threshold_m!r}")


def _fabric_side(layout: Layout, fabric_margin_m: float) -> float:
    """The longer side of the fabric (the grid and its margin), in metres."""
    return max(layout.width_m, layout.height_m) + 2 * fabric_margin_m


def _top_view_size(layout: Layout, fabric_margin_m: float) -> tuple[float, float]:
    """Figure size (inches): the fabric at a common scale, room for the legend on the right."""
    scale = 4.2 / max(_fabric_side(layout, fabric_margin_m), 1e-9)
    return (
        max(3.0, (layout.width_m + 2 * fabric_margin_m) * scale + 1.8),
        max(3.0, (layout.height_m + 2 * fabric_margin_m) * scale + 0.6),
    )


def _draw_items(
    ax: Any, items: _TopViewItems, colour: Mapping[str, Any], threshold_m: float | None
) -> None:
    """Tracks (lines), starts (circles), ends (crosses), targets (stars, threshold circles)."""
    from matplotlib.patches import Circle

    for name, arr in items.tracks.items():
        shown = arr[decimate(arr.shape[0])]
        ax.plot(shown[:, 0], shown[:, 1], color=colour[name], linewidth=1.4, label=name, zorder=4)
    for name, (x, y) in items.starts.items():
        ax.plot(x, y, marker="o", markersize=5, color=colour[name], linestyle="none", zorder=5)
    for name, (x, y) in items.ends.items():
        ax.plot(
            x, y, marker="x", markersize=6, mew=1.6, color=colour[name], linestyle="none", zorder=5
        )
    for name, (x, y) in items.targets.items():
        ax.plot(
            x,
            y,
            marker="*",
            markersize=9,
            color=colour[name],
            markeredgecolor="black",
            markeredgewidth=0.4,
            linestyle="none",
            zorder=6,
        )
        if threshold_m is not None:
            ax.add_patch(
                Circle(
                    (x, y),
                    threshold_m,
                    fill=False,
                    edgecolor=colour[name],
                    linestyle=(0, (2, 2)),
                    linewidth=0.9,
                    zorder=4,
                )
            )


def _set_top_view_limits(
    ax: Any,
    layout: Layout,
    fabric_margin_m: float,
    items: _TopViewItems,
    threshold_m: float | None,
) -> None:
    """Limits: the fabric plus anything drawn outside it, padded; equal aspect, labels."""
    half_w = layout.width_m / 2
    half_h = layout.height_m / 2
    xs = [-half_w - fabric_margin_m, half_w + fabric_margin_m]
    ys = [-half_h - fabric_margin_m, half_h + fabric_margin_m]
    for arr in items.tracks.values():
        finite = _finite_rows(arr)
        if finite.shape[0]:
            xs += [float(finite[:, 0].min()), float(finite[:, 0].max())]
            ys += [float(finite[:, 1].min()), float(finite[:, 1].max())]
    radius = threshold_m or 0.0
    for group, r in ((items.starts, 0.0), (items.ends, 0.0), (items.targets, radius)):
        for x, y in group.values():
            if math.isfinite(x) and math.isfinite(y):
                xs += [x - r, x + r]
                ys += [y - r, y + r]
    pad = 0.04 * _fabric_side(layout, fabric_margin_m)
    ax.set_xlim(min(xs) - pad, max(xs) + pad)
    ax.set_ylim(min(ys) - pad, max(ys) + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]", fontsize=9)
    ax.set_ylabel("y [m]", fontsize=9)


def _top_view_legend(
    ax: Any,
    items: _TopViewItems,
    colour: Mapping[str, Any],
    threshold_m: float | None,
    dead: bool = False,
) -> None:
    """One line per track, then the marker kinds drawn; none if nothing is drawn."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=colour[name], linewidth=1.4, label=name) for name in items.tracks
    ]
    markers = []
    if items.starts:
        markers.append(Line2D([], [], marker="o", color="0.3", linestyle="none", label="start"))
    if items.ends:
        markers.append(
            Line2D([], [], marker="x", mew=1.6, color="0.3", linestyle="none", label="end")
        )
    if items.targets:
        markers.append(
            Line2D([], [], marker="*", markersize=9, color="0.3", linestyle="none", label="target")
        )
    if threshold_m is not None and items.targets:
        markers.append(
            Line2D([], [], color="0.3", linestyle=(0, (2, 2)), label=f"threshold {threshold_m:g} m")
        )
    if dead:
        markers.append(
            Line2D([], [], marker="x", mew=2.5, color="tab:red", ls="none", label="dead actuator")
        )
    if handles or markers:
        ax.legend(
            handles=handles + markers,
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            fontsize=7,
            frameon=False,
            borderaxespad=0.0,
        )


def plot_top_view(
    layout: Layout,
    tracks: Mapping[str, ArrayLike],
    path: str | os.PathLike[str],
    *,
    starts: Mapping[str, ArrayLike] | None = None,
    ends: Mapping[str, ArrayLike] | None = None,
    targets: Mapping[str, ArrayLike] | None = None,
    threshold_m: float | None = None,
    title: str | None = None,
    fabric_margin_m: float = 0.1,
    dead_actuators: Sequence[int] = (),
) -> Path:
    """Top view of the platform with object tracks; writes a PNG at 150 dpi.

    Platform axes (x right, y up, metres, equal aspect). ``tracks`` maps an object name to
    an array (N, 2) of xy. Starts (circles) and ends (crosses) default to the first and last
    finite point of each track; ``targets`` (stars) and, with ``threshold_m``, a circle of
    that radius around each target are drawn in the object's colour; ``dead_actuators`` are
    marked with a red cross. Returns the path.
    """
    _check_top_view_sizes(fabric_margin_m, threshold_m)
    items = _TopViewItems.build(tracks, starts, ends, targets)
    colour = _colours(items.names())
    fig = _new_figure(_top_view_size(layout, fabric_margin_m))
    ax = fig.add_subplot(1, 1, 1)
    _paper_style(ax)
    draw_layout(ax, layout, fabric_margin_m)
    if dead_actuators:
        xy = np.array([layout.actuator_xy(a) for a in dead_actuators])
        ax.plot(xy[:, 0], xy[:, 1], "x", color="tab:red", ms=12, mew=2.5, zorder=4)
    _draw_items(ax, items, colour, threshold_m)
    _set_top_view_limits(ax, layout, fabric_margin_m, items, threshold_m)
    if title:
        ax.set_title(title, fontsize=10)
    _top_view_legend(ax, items, colour, threshold_m, bool(dead_actuators))
    fig.tight_layout()
    return _save(fig, path)


def plot_actuators(
    times: ArrayLike,
    heights: ArrayLike,
    path: str | os.PathLike[str],
    labels: Sequence[str] | None = None,
    *,
    title: str | None = None,
) -> Path:
    """Actuator heights over time, one line per actuator; writes a PNG at 150 dpi.

    ``times`` has shape (N,), ``heights`` (N, n_actuators) in metres; ``labels`` defaults to
    ``A0, A1, ...``. Over :data:`MAX_ACTUATOR_LINES` actuators, only the ones that travelled
    furthest are lines, over a band of all actuators' lowest to highest height; at most
    :data:`MAX_LINE_POINTS` times are drawn. Returns the path.
    """
    try:
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        h = np.asarray(heights, dtype=np.float64)
    except (TypeError, ValueError):
        raise RunFolderError("times and heights must be numbers") from None
    if h.ndim == 1:
        h = h.reshape(-1, 1)
    if h.ndim != 2 or h.shape[0] != t.size:
        raise RunFolderError(
            f"heights must have shape (N, n_actuators) with N = {t.size} times, got {h.shape}"
        )
    n = h.shape[1]
    names = list(labels) if labels is not None else [f"A{i}" for i in range(n)]
    if len(names) != n:
        raise RunFolderError(f"got {len(names)} labels for {n} actuators")

    rows = decimate(t.size)
    t, h = t[rows], h[rows]
    shown = _actuators_shown(h)
    colour = _colours([str(i) for i in shown])
    fig = _new_figure((6.0, 3.2))
    ax = fig.add_subplot(1, 1, 1)
    _paper_style(ax)
    ax.axhline(0.0, color="0.75", linewidth=0.6, zorder=0)
    if len(shown) < n:  # the band of all actuators under the lines of the busiest ones
        ax.fill_between(
            t,
            np.fmin.reduce(h, axis=1),
            np.fmax.reduce(h, axis=1),
            color=_BAND,
            linewidth=0,
            zorder=1,
            label=f"all {n} (range)",
        )
    for i in shown:
        ax.plot(t, h[:, i], color=colour[str(i)], linewidth=1.1, label=names[i], zorder=2)
    ax.set_xlabel("time [s]", fontsize=9)
    ax.set_ylabel("height [m]", fontsize=9)
    if t.size:
        ax.set_xlim(float(np.nanmin(t)), float(np.nanmax(t)) if t.size > 1 else float(t[0]) + 1)
    if title:
        ax.set_title(title, fontsize=10)
    if n > 0:
        entries = len(shown) + (len(shown) < n)
        ax.legend(
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            fontsize=7,
            frameon=False,
            borderaxespad=0.0,
            ncol=1 if entries <= 10 else 2,
        )
    fig.tight_layout()
    return _save(fig, path)


def _actuators_shown(heights: NDArray[np.float64]) -> list[int]:
    """Every actuator, or on a large grid the :data:`MAX_ACTUATOR_LINES` that travelled
    furthest (highest minus lowest height; ties to the lower number), in number order."""
    n = heights.shape[1]
    if n <= MAX_ACTUATOR_LINES:
        return list(range(n))
    if heights.shape[0] == 0:
        return list(range(MAX_ACTUATOR_LINES))
    travel = np.fmax.reduce(heights, axis=0) - np.fmin.reduce(heights, axis=0)
    travel = np.where(np.isfinite(travel), travel, -1.0)
    busiest = np.argsort(-travel, kind="stable")[:MAX_ACTUATOR_LINES]
    return sorted(int(i) for i in busiest)


__all__ = ["MAX_ACTUATOR_LINES", "MAX_LINE_POINTS", "decimate", "plot_actuators", "plot_top_view"]

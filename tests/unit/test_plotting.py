"""Figures: the PNG exists, is a real image of plausible size and is not blank."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.image import imread

from mantagrid import plotting
from mantagrid.errors import RunFolderError
from mantagrid.layout import Layout
from mantagrid.plotting import (
    MAX_ACTUATOR_LINES,
    MAX_LINE_POINTS,
    decimate,
    plot_actuators,
    plot_top_view,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
LAYOUT = Layout(2, 2)


def _tracks() -> dict[str, np.ndarray]:
    s = np.linspace(0.0, 1.0, 40)
    return {
        "box": np.column_stack([-0.3 + 0.5 * s, 0.25 * np.sin(3 * s)]),
        "puck": np.column_stack([0.3 - 0.2 * s, -0.3 + 0.5 * s]),
    }


def _check_png(path: Path, min_side: int = 300) -> np.ndarray:
    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    image = imread(path)
    assert image.ndim == 3 and image.shape[2] in (3, 4)
    height, width = image.shape[:2]
    assert min_side <= height <= 4000
    assert min_side <= width <= 4000
    rgb = np.round(image[:, :, :3] * 255).astype(np.uint8).reshape(-1, 3)
    colours = np.unique(rgb, axis=0)
    assert len(colours) >= 8, f"only {len(colours)} distinct colours: the figure looks blank"
    return image


def _has_colour(image: np.ndarray, rgb: tuple[float, float, float], tol: float = 0.03) -> bool:
    diff = np.abs(image[:, :, :3] - np.array(rgb)).max(axis=2)
    return bool((diff < tol).sum() >= 20)


def test_top_view_png(tmp_path: Path) -> None:
    target = tmp_path / "figs" / "top.png"
    out = plot_top_view(
        LAYOUT,
        _tracks(),
        target,
        targets={"box": (0.2, 0.2), "puck": (0.1, 0.3)},
        threshold_m=0.05,
        title="push test",
    )
    assert out == target
    image = _check_png(target)
    # the first two tab10 colours (blue, orange) of the two tracks are drawn
    assert _has_colour(image, (0x1F / 255, 0x77 / 255, 0xB4 / 255))
    assert _has_colour(image, (0xFF / 255, 0x7F / 255, 0x0E / 255))
    # the light module fill is present
    assert _has_colour(image, (0xEE / 255, 0xF1 / 255, 0xF6 / 255))


def test_top_view_is_wider_than_tall_for_a_wide_grid(tmp_path: Path) -> None:
    path = tmp_path / "wide.png"
    plot_top_view(Layout(1, 4), {}, path)
    height, width = imread(path).shape[:2]
    assert width > 1.5 * height


def _aspect(path: Path) -> float:
    height, width = imread(path).shape[:2]
    return width / height


def test_top_view_explicit_starts_ends_and_nan_gaps(tmp_path: Path) -> None:
    tracks = _tracks()
    tracks["box"][10:15] = np.nan  # tracking dropout
    path = plot_top_view(
        LAYOUT,
        tracks,
        tmp_path / "top.png",
        starts={"box": (-0.3, 0.0)},
        ends={"box": np.array([0.2, 0.0])},
        fabric_margin_m=0.0,
    )
    _check_png(path)
    # an explicit start is drawn where it is given, not at the track's first point: one a
    # metre left of the grid widens the view (equal aspect, so the image gets wider)
    plain = plot_top_view(LAYOUT, tracks, tmp_path / "plain.png", fabric_margin_m=0.0)
    far = plot_top_view(
        LAYOUT, tracks, tmp_path / "far.png", starts={"box": (-1.5, 0.0)}, fabric_margin_m=0.0
    )
    assert _aspect(far) > 1.4 * _aspect(plain)


def test_no_side_effects_and_no_pyplot(tmp_path: Path) -> None:
    # a fresh interpreter: importing the module loads no matplotlib; plotting never
    # loads pyplot (so it cannot switch pyplot's backend)
    code = f"""
import sys
import mantagrid.plotting as p
assert "matplotlib" not in sys.modules, "matplotlib imported at import time"
from mantagrid.layout import Layout
p.plot_top_view(Layout(2, 2), {{"a": [[0.0, 0.0], [0.1, 0.1]]}}, {str(tmp_path / "t.png")!r})
assert "matplotlib.pyplot" not in sys.modules, "pyplot was imported"
print("ok")
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"
    assert (tmp_path / "t.png").is_file()


def test_top_view_bad_inputs(tmp_path: Path) -> None:
    with pytest.raises(RunFolderError, match=r"shape \(N, 2\)"):
        plot_top_view(LAYOUT, {"box": np.zeros((5, 3))}, tmp_path / "a.png")
    with pytest.raises(RunFolderError, match="threshold_m"):
        plot_top_view(LAYOUT, {}, tmp_path / "a.png", threshold_m=-1.0)
    assert not (tmp_path / "a.png").exists()


def test_actuators_png(tmp_path: Path) -> None:
    times = np.linspace(0.0, 5.0, 51)
    heights = np.column_stack([0.1 * np.sin(times + i) for i in range(LAYOUT.n_actuators)])
    path = plot_actuators(times, heights, tmp_path / "act.png", [f"A{i}" for i in range(9)])
    image = _check_png(path, min_side=200)
    assert image.shape[1] > image.shape[0]
    assert _has_colour(image, (0x1F / 255, 0x77 / 255, 0xB4 / 255))


def test_actuators_shape_checks(tmp_path: Path) -> None:
    with pytest.raises(RunFolderError, match="N = 3 times"):
        plot_actuators([0, 1, 2], np.zeros((4, 9)), tmp_path / "a.png")
    with pytest.raises(RunFolderError, match="2 labels for 9 actuators"):
        plot_actuators([0, 1, 2], np.zeros((3, 9)), tmp_path / "a.png", ["a", "b"])


@pytest.mark.parametrize("n", [0, 1, 2, 3, 50, 1999, 2000, 2001, 10_007, 1_000_000])
@pytest.mark.parametrize("max_points", [2, 3, 100, MAX_LINE_POINTS])
def test_decimate_keeps_first_and_last_and_bounds_the_count(n: int, max_points: int) -> None:
    idx = decimate(n, max_points)
    assert len(idx) == min(n, max_points)
    if n:
        assert idx[0] == 0 and idx[-1] == n - 1
    assert np.all(np.diff(idx) > 0)  # ascending, no index twice
    if n > max_points:  # evenly spread: no gap more than one step wider than the mean
        gaps = np.diff(idx)
        assert gaps.max() - gaps.min() <= 1


def test_decimate_needs_two_points() -> None:
    with pytest.raises(RunFolderError, match="at least 2"):
        decimate(10, 1)


@dataclass
class _Drawn:
    patches: int
    collections: int
    lines: int
    texts: int
    longest_line: int
    labels: list[str]


def _capture(monkeypatch: pytest.MonkeyPatch) -> list[_Drawn]:
    """What each figure held when it was saved (the figure is cleared after saving)."""
    drawn: list[_Drawn] = []
    save = plotting._save

    def spy(fig: Any, path: Any) -> Path:
        (ax,) = fig.axes
        drawn.append(
            _Drawn(
                patches=len(ax.patches),
                collections=len(ax.collections),
                lines=len(ax.lines),
                texts=len(ax.texts),
                longest_line=max((len(line.get_xdata()) for line in ax.lines), default=0),
                labels=[line.get_label() for line in ax.lines],
            )
        )
        return save(fig, path)

    monkeypatch.setattr(plotting, "_save", spy)
    return drawn


def test_top_view_of_a_large_grid_draws_a_bounded_figure(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    drawn = _capture(monkeypatch)
    s = np.linspace(0.0, 1.0, 100_000)  # a long run's track
    track = np.column_stack([-15.0 + 30.0 * s, 10.0 * np.sin(6 * s)])
    for layout in (Layout(2, 2), Layout(64, 64)):
        plot_top_view(layout, {"sphere": track}, tmp_path / f"{layout.grid}.png", threshold_m=0.03)
    small, large = drawn
    # as many artists on 4096 modules as on 4 (a patch per module took a minute to draw)
    assert large.patches == small.patches <= 4
    assert large.collections == small.collections <= 3
    assert large.texts == 0  # no per-module or per-actuator labels on a large grid
    assert large.longest_line == MAX_LINE_POINTS
    _check_png(tmp_path / "64x64.png")


def test_actuators_of_a_large_grid_draw_the_busiest_few(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    drawn = _capture(monkeypatch)
    n = Layout(64, 64).n_actuators
    times = np.linspace(0.0, 30.0, 300)
    heights = np.zeros((times.size, n))
    busy = [7, 100, 2000, 4224]
    for k, a in enumerate(busy):
        heights[:, a] = (0.05 + 0.01 * k) * np.sin(times)
    heights[:, 3000] = np.nan  # an actuator never measured
    plot_actuators(times, heights, tmp_path / "act.png", [f"A{i}" for i in range(n)])
    (figure,) = drawn
    assert figure.lines <= MAX_ACTUATOR_LINES + 1  # the lines and the zero line
    assert {f"A{a}" for a in busy} <= set(figure.labels)
    assert figure.collections == 1  # the band of all actuators
    _check_png(tmp_path / "act.png", min_side=200)


def test_actuators_of_a_long_run_are_thinned(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    drawn = _capture(monkeypatch)
    times = np.linspace(0.0, 600.0, 60_001)
    heights = np.column_stack([0.1 * np.sin(times + i) for i in range(3)])
    plot_actuators(times, heights, tmp_path / "act.png")
    (figure,) = drawn
    assert figure.lines == 3 + 1
    assert figure.longest_line == MAX_LINE_POINTS
    assert figure.collections == 0  # every actuator is a line: no band

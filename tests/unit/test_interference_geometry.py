"""Why edge-adjacent interference exceeds diagonal interference, on planar modules.

The interference experiment's target-reaching scenarios tour M0 along its axes
(``TARGET_TOUR``). On planar (bilinear) modules a tilt of M0 along an axis gives the centre of
the edge-adjacent module M2 sqrt(2) times the slope it gives the diagonal module M3, because
it moves both actuators M0 shares with M2 and one of them is the only one it shares with M3.
A tilt along the diagonal towards A4 moves A4 alone and gives both the same slope: that
direction cannot show the paper's adjacent > diagonal, which is why the tour avoids it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mantagrid.control.compensation import module_plane
from mantagrid.control.position import tilt_commands
from mantagrid.experiments.interference.scenarios import SCENARIOS, TARGET_TOUR
from mantagrid.layout import Layout

LAYOUT = Layout(2, 2)


def m0_commands(theta_zx: float, theta_zy: float) -> dict[int, float]:
    """The position controller's noise-free commands for M0's four corners."""
    cx, cy = LAYOUT.module_center(0)
    actuators = LAYOUT.actuators_of(0)
    corners = np.array([np.subtract(LAYOUT.actuator_xy(a), (cx, cy)) for a in actuators])
    return dict(zip(actuators, tilt_commands(theta_zx, theta_zy, corners), strict=True))


def centre_slope(module: int, heights: dict[int, float]) -> float:
    """|grad z| at a module's centre, from the bilinear patch through its corners (computed
    here from the corners, independently of the planar fit used by the strategies)."""
    a = LAYOUT.actuators_of(module)
    z = {LAYOUT.actuator_xy(i): heights.get(i, 0.0) for i in a}
    xs = sorted({x for x, _ in z})
    ys = sorted({y for _, y in z})
    pitch = xs[1] - xs[0]
    dzdx = ((z[(xs[1], ys[0])] - z[(xs[0], ys[0])]) + (z[(xs[1], ys[1])] - z[(xs[0], ys[1])])) / (
        2 * pitch
    )
    dzdy = ((z[(xs[0], ys[1])] - z[(xs[0], ys[0])]) + (z[(xs[1], ys[1])] - z[(xs[1], ys[0])])) / (
        2 * pitch
    )
    return math.hypot(dzdx, dzdy)


def test_the_tour_runs_along_m0s_axes_towards_its_two_neighbours() -> None:
    (cx, cy), (_, m2y), (m1x, _) = (LAYOUT.module_center(m) for m in (0, 2, 1))
    directions = [w for w in TARGET_TOUR if w != (0.0, 0.0)]
    assert all(min(abs(dx), abs(dy)) == 0.0 for dx, dy in directions)  # along an axis
    assert any(np.sign(dy) == np.sign(m2y - cy) and dx == 0 for dx, dy in directions)
    assert any(np.sign(dx) == np.sign(m1x - cx) and dy == 0 for dx, dy in directions)
    for key in ("target_adjacent", "target_diagonal"):
        assert SCENARIOS[key].active[0].waypoints == TARGET_TOUR


@settings(max_examples=50, deadline=None)
@given(st.floats(math.radians(0.5), math.radians(20.0)), st.sampled_from([-1.0, 1.0]))
def test_an_axis_tilt_gives_the_adjacent_module_sqrt2_times_the_diagonal_slope(
    angle: float, sign: float
) -> None:
    for theta in ((sign * angle, 0.0), (0.0, sign * angle)):
        heights = m0_commands(*theta)
        adjacent, diagonal = centre_slope(2, heights), centre_slope(3, heights)
        assert adjacent == pytest.approx(math.sqrt(2.0) * diagonal, rel=1e-9)
        # the planar fit the compensation strategies use agrees
        for m, expected in ((2, adjacent), (3, diagonal)):
            plane = module_plane(LAYOUT, m, heights)
            assert math.hypot(*plane.slope(LAYOUT.pitch_m)) == pytest.approx(expected, rel=1e-9)


@settings(max_examples=50, deadline=None)
@given(st.floats(math.radians(0.5), math.radians(20.0)))
def test_a_tilt_towards_a4_gives_both_neighbours_the_same_slope(angle: float) -> None:
    cx, cy = LAYOUT.module_center(0)
    ax, ay = LAYOUT.actuator_xy(4)
    # tilt so that M0 falls towards A4 (the controller's sign: theta = -PID(error))
    ux, uy = np.sign(ax - cx), np.sign(ay - cy)
    heights = m0_commands(-ux * angle, -uy * angle)
    assert abs(heights[4]) > 0.0
    assert heights[1] == pytest.approx(0.0, abs=1e-3) and heights[3] == pytest.approx(0.0, abs=1e-3)
    assert centre_slope(2, heights) == pytest.approx(centre_slope(3, heights), rel=1e-3)

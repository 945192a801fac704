"""The passing primitive (Algorithm 1): actuators to raise, directions, retry escalation."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mantagrid.control.passing import (
    PASS_DIRECTIONS,
    PassingSchedule,
    RetryPolicy,
    actuators_to_raise,
    directional_passing_commands,
    escalate,
    retry_schedules,
    shared_left_right,
)
from mantagrid.errors import ConfigError, LayoutError
from mantagrid.layout import Layout


@st.composite
def grid_pair(draw: st.DrawFn) -> tuple[Layout, int, int]:
    rows = draw(st.integers(1, 8))
    cols = draw(st.integers(1, 8))
    if rows * cols < 2:
        cols = 2
    layout = Layout(rows, cols)
    src = draw(st.integers(0, layout.n_modules - 1))
    dst = draw(st.sampled_from(layout.edge_neighbours(src)))
    return layout, src, dst


@given(grid_pair(), st.sampled_from(PASS_DIRECTIONS))
def test_raise_rule_covers_both_modules_exactly(
    pair: tuple[Layout, int, int], direction: str
) -> None:
    layout, src, dst = pair
    acts = actuators_to_raise(layout, src, dst, direction)  # type: ignore[arg-type]
    raised, lowered = set(acts.raised), set(acts.lowered)
    assert not raised & lowered
    assert raised | lowered == set(layout.actuators_of(src)) | set(layout.actuators_of(dst))
    assert set(layout.exclusive_actuators(src, dst)) <= raised
    assert set(layout.exclusive_actuators(dst, src)) <= lowered
    shared = set(layout.shared_actuators(src, dst))
    if direction == "center":
        assert acts.side_raised is None and shared <= lowered
    else:
        assert acts.side_raised in shared and len(shared & lowered) == 1


@given(grid_pair())
def test_left_and_right_are_relative_to_the_travel(pair: tuple[Layout, int, int]) -> None:
    layout, src, dst = pair
    left, right = shared_left_right(layout, src, dst)
    dx, dy = layout.direction(src, dst)
    # the left actuator lies to the left of the travel: cross(travel, left - right) > 0
    lx, ly = layout.actuator_xy(left)
    rx, ry = layout.actuator_xy(right)
    assert dx * (ly - ry) - dy * (lx - rx) > 0
    # passing "left" keeps the left one lowered (the object crosses near it)
    assert left in actuators_to_raise(layout, src, dst, "left").lowered
    assert right in actuators_to_raise(layout, src, dst, "right").lowered
    # reversing the travel swaps left and right
    assert shared_left_right(layout, dst, src) == (right, left)


@given(grid_pair(), st.sampled_from(PASS_DIRECTIONS), st.floats(0.01, 0.2))
def test_slope_descends_from_src_to_dst(
    pair: tuple[Layout, int, int], direction: str, h: float
) -> None:
    layout, src, dst = pair
    commands = directional_passing_commands(layout, src, dst, h, direction)  # type: ignore[arg-type]
    src_mean = np.mean([commands[a] for a in layout.actuators_of(src)])
    dst_mean = np.mean([commands[a] for a in layout.actuators_of(dst)])
    assert src_mean > dst_mean
    others = (
        set(range(layout.n_actuators))
        - set(layout.actuators_of(src))
        - set(layout.actuators_of(dst))
    )
    assert all(commands[a] == 0.0 for a in others)


def test_paper_square_small_and_large() -> None:
    """On the 2x2 square M0->M2->M3->M1 the central actuator A4 is on the traveller's left:
    'left' crosses near A4 (small square) by raising the outer actuator, 'right' raises A4."""
    layout = Layout.from_grid("2x2")
    for src, dst in ((0, 2), (2, 3), (3, 1), (1, 0)):
        left, right = shared_left_right(layout, src, dst)
        assert left == 4
        assert actuators_to_raise(layout, src, dst, "right").side_raised == 4
        assert actuators_to_raise(layout, src, dst, "left").side_raised == right


def test_non_adjacent_pair_is_refused() -> None:
    with pytest.raises(LayoutError, match="edge-adjacent"):
        actuators_to_raise(Layout.from_grid("2x2"), 0, 3)


@given(
    st.floats(0.01, 0.2),
    st.floats(0.1, 3.0),
    st.integers(0, 10),
    st.floats(1.0, 2.0),
    st.floats(1.0, 2.0),
)
def test_retry_escalation_is_bounded_and_monotone(
    h: float, t: float, retries: int, h_growth: float, t_growth: float
) -> None:
    policy = RetryPolicy(
        max_retries=retries, h_growth=h_growth, t_growth=t_growth, h_max_m=0.2, t_raise_max_s=3
    )
    schedules = retry_schedules(PassingSchedule(h_raise_m=h, t_raise_s=t), policy)
    assert len(schedules) == retries + 1
    for a, b in itertools.pairwise(schedules):
        assert a.h_raise_m <= b.h_raise_m <= max(0.2, h)
        assert a.t_raise_s <= b.t_raise_s <= max(3.0, t)


def test_escalate_grows_then_caps() -> None:
    policy = RetryPolicy(h_growth=2.0, t_growth=2.0, h_max_m=0.15, t_raise_max_s=2.0)
    s = escalate(PassingSchedule(h_raise_m=0.1, t_raise_s=0.8), policy)
    assert (s.h_raise_m, s.t_raise_s) == (0.15, 1.6)
    s = escalate(s, policy)
    assert (s.h_raise_m, s.t_raise_s) == (0.15, 2.0)


@pytest.mark.parametrize("kwargs", [{"max_retries": -1}, {"h_growth": 0.9}, {"t_raise_max_s": 0.0}])
def test_bad_retry_policy(kwargs: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        RetryPolicy(**kwargs)  # type: ignore[arg-type]

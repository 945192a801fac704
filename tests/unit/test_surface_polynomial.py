"""The polynomial form of the surface and the period's tile plan, from first principles:
the polynomial is the surface (values and slopes), it is linear in the heights and sags,
a level platform's surface has the grid's mirror symmetries, and the plan follows the
actuators' first-order lag exactly and puts each tile under where its object will be."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mantagrid.errors import PlatformError
from mantagrid.layout import Layout
from mantagrid.platform.surface.tiles import PARKED_Z, TilePlanner
from mantagrid.surface import SurfaceShape, default_params
from mantagrid.surface.polynomial import (
    evaluate_patches,
    patch_coefficients,
    patch_values,
    supports_polynomial,
)

PARAMS = default_params()
DRAPED = PARAMS.model_copy(update={"slack_ratio": 1.3, "interior_sag_m": -0.1, "margin_m": 0.0})
grids = st.tuples(st.integers(1, 5), st.integers(1, 5)).map(lambda rc: Layout(*rc))


def _points(layout: Layout, rng: np.random.Generator, n: int = 400) -> tuple[np.ndarray, ...]:
    """Points over the grid, on the skirt and off the sheet."""
    reach = 0.6 * max(layout.width_m, layout.height_m) + 0.1
    return rng.uniform(-reach, reach, n), rng.uniform(-reach, reach, n)


@settings(max_examples=25, deadline=None)
@given(grids, st.integers(0, 10_000))
def test_the_polynomial_is_the_surface(layout: Layout, seed: int) -> None:
    rng = np.random.default_rng(seed)
    heights = rng.uniform(-0.2, 0.2, layout.n_actuators)
    x, y = _points(layout, rng)
    for params in (PARAMS, DRAPED):
        shape = SurfaceShape(layout, params)
        sags = shape.sags(heights)
        expected = shape.height_and_gradient(x, y, heights, sags)
        got = evaluate_patches(shape, patch_coefficients(shape, heights, sags), x, y)
        for a, b in zip(expected, got, strict=True):
            np.testing.assert_allclose(b.astype(float), a.astype(float), atol=1e-12)


def test_the_coefficients_are_linear_in_heights_and_sags() -> None:
    layout = Layout(3, 4)
    shape = SurfaceShape(layout, PARAMS)
    rng = np.random.default_rng(1)
    h1, h2 = (rng.uniform(-0.2, 0.2, layout.n_actuators) for _ in range(2))
    s1, s2 = shape.sags(h1), shape.sags(h2)
    mixed = tuple(0.3 * a + 0.7 * b for a, b in zip(s1, s2, strict=True))
    blend = patch_coefficients(shape, 0.3 * h1 + 0.7 * h2, mixed)
    np.testing.assert_allclose(
        blend,
        0.3 * patch_coefficients(shape, h1, s1) + 0.7 * patch_coefficients(shape, h2, s2),
        atol=1e-15,
    )
    # channels are evaluated independently, at once
    x, y = _points(layout, rng, 50)
    values, *_ = patch_values(
        shape, np.stack([patch_coefficients(shape, h, s) for h, s in ((h1, s1), (h2, s2))], 1), x, y
    )
    for channel, (h, s) in enumerate(((h1, s1), (h2, s2))):
        z, *_ = evaluate_patches(shape, patch_coefficients(shape, h, s), x, y)
        inside = (np.abs(x) < layout.width_m / 2) & (np.abs(y) < layout.height_m / 2)
        np.testing.assert_allclose(values[channel, 0][inside], z[inside], atol=1e-12)


@pytest.mark.parametrize("grid", ["2x2", "3x3", "2x4"])
def test_a_level_platform_has_the_grids_mirror_symmetries(grid: str) -> None:
    layout = Layout.from_grid(grid)
    shape = SurfaceShape(layout, PARAMS)
    rng = np.random.default_rng(2)
    x = rng.uniform(-layout.width_m / 2, layout.width_m / 2, 200)
    y = rng.uniform(-layout.height_m / 2, layout.height_m / 2, 200)
    level = np.zeros(layout.n_actuators)
    z, _ = shape.height(x, y, level)
    for mx, my in ((-1, 1), (1, -1), (-1, -1)):
        mirrored, _ = shape.height(mx * x, my * y, level)
        np.testing.assert_allclose(mirrored, z, atol=1e-12)


def test_the_polynomial_form_needs_parabolic_profiles() -> None:
    shape = SurfaceShape(Layout(2, 2), PARAMS.model_copy(update={"edge_profile_exponent": 0.8}))
    assert not supports_polynomial(shape)
    with pytest.raises(PlatformError, match="parabolic"):
        patch_coefficients(shape, np.zeros(9), shape.sags(np.zeros(9)))


def _planner(layout: Layout, alpha: float = 0.2, lead: float = 0.0) -> TilePlanner:
    return TilePlanner(SurfaceShape(layout, PARAMS), 0.01, alpha, 0.71, lead)


def test_the_plan_follows_the_first_order_lag_exactly() -> None:
    layout = Layout(2, 2)
    planner = _planner(layout, alpha=0.2)
    start = np.random.default_rng(3).uniform(-0.1, 0.1, layout.n_actuators)
    target = np.full(layout.n_actuators, 0.05)
    plan = planner.plan(start, target, 10, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    heights = start.copy()
    for _ in range(10):
        previous = heights.copy()
        heights += 0.2 * (target - heights)
    np.testing.assert_allclose(plan.end_heights, heights, atol=1e-15)
    np.testing.assert_allclose(plan.end_rates, (heights - previous) / 0.01, atol=1e-12)


def test_tiles_go_under_the_objects_on_the_surface_of_each_step() -> None:
    layout = Layout(2, 2)
    planner = _planner(layout, alpha=0.3)
    shape = planner.shape
    start = np.zeros(layout.n_actuators)
    target = np.asarray(layout.actuator_positions)[:, 0] * 0.2  # a tilt along x
    position = np.array([[-0.2, 0.1, 0.75], [0.3, -0.3, 0.75], [0.0, 0.9, 0.75]])
    velocity = np.array([[0.4, 0.0, 0.0], [0.0, -0.2, 0.0], [0.0, 0.0, 0.0]])
    accel = np.array([[0.0, 1.0, -9.8], [50.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    plan = planner.plan(start, target, 10, position, velocity, accel)
    heights = start.copy()
    for j in range(10):
        heights = heights + 0.3 * (target - heights)
        t = 0.01 * j
        norm = np.maximum(np.linalg.norm(accel[:, :2], axis=1), 1e-12)
        clipped = accel[:, :2] * np.minimum(1.0, 9.81 / norm)[:, None]
        xy = position[:, :2] + velocity[:, :2] * t + 0.5 * clipped * t * t
        np.testing.assert_allclose(plan.positions[j, :, :2], xy, atol=1e-12)
        z, gx, gy, on_sheet = shape.height_and_gradient(xy[:, 0], xy[:, 1], heights)
        assert on_sheet.tolist() == [True, True, False]  # the third is off the sheet
        np.testing.assert_allclose(plan.positions[j, :2, 2], z[:2] + 0.71, atol=1e-12)
        normal = np.stack([-gx, -gy, np.ones(3)], axis=1)
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        w, qx, qy, qz = plan.quaternions[j].T  # the tile's +z axis, rotated
        tile_z = np.stack(
            [2 * (qx * qz + w * qy), 2 * (qy * qz - w * qx), 1 - 2 * (qx**2 + qy**2)], 1
        )
        np.testing.assert_allclose(tile_z[:2], normal[:2], atol=1e-12)
    assert np.all(plan.positions[:, 2, 2] == PARKED_Z)


def test_a_rising_surface_raises_the_tile_by_the_lead_and_a_falling_one_does_not() -> None:
    layout = Layout(1, 1)
    centre = np.array([[0.0, 0.0, 0.75]])
    still = np.zeros((1, 3))
    lifted, plain = _planner(layout, 0.2, lead=0.05), _planner(layout, 0.2)
    for target in (0.1, -0.1):
        heights, goal = np.zeros(4), np.full(4, target)
        a = lifted.plan(heights, goal, 10, centre, still, still).positions[:, 0, 2]
        b = plain.plan(heights, goal, 10, centre, still, still).positions[:, 0, 2]
        if target > 0:
            rise = np.diff(np.concatenate([[0.0], target * (1 - 0.8 ** np.arange(1, 11))])) / 0.01
            # at the centre the rise is the actuators' (the sags' change adds to it a little)
            np.testing.assert_allclose(a - b, 0.05 * rise, rtol=0.02)
        else:
            np.testing.assert_allclose(a, b, atol=1e-15)


def test_frames_cannot_be_skipped_where_every_frame_counts() -> None:
    from mantagrid.platform.tracking import SimulatedTracker, TrackerConfig

    tracker = SimulatedTracker(TrackerConfig(noise_std_m=0.001), ["a"], 0)
    assert tracker.uses_every_frame
    with pytest.raises(PlatformError, match="skipped"):
        tracker.skip(2)
    plain = SimulatedTracker(TrackerConfig(), ["a"], 0)
    plain.skip(3)
    assert plain.next_frame_index == 3 and plain.frames_taken == 3

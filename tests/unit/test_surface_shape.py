"""The reduced-order surface, from first principles: it passes through every actuator top,
is continuous across module boundaries, couples neighbours through shared actuators only,
sags below the corners' patch, and its gradient is the derivative of its heights."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.surface import (
    SurfaceParams,
    SurfaceShape,
    default_params,
    load_params,
    save_params,
)
from mantagrid.surface.fit import ShapeSample, ShapeSearch, fit_shape
from mantagrid.surface.shape import catenary_mid_sag, catenary_sag_table

PARAMS = SurfaceParams(
    inner_edge_sag_m=0.02,
    outer_edge_sag_m=0.005,
    interior_sag_m=0.01,
    edge_profile_exponent=0.8,
    interior_profile_exponent=0.6,
    stretch_gain=40.0,
    cross_stretch=0.5,
)

DRAPED = SurfaceParams(
    slack_ratio=1.3,
    interior_sag_m=-0.1,
    margin_m=0.0,
    edge_profile_exponent=1.0,
    interior_profile_exponent=1.0,
)
"""A draped sheet: catenary boundaries of 1.3 x the pitch of cloth, a shallower interior."""

grids = st.tuples(st.integers(1, 5), st.integers(1, 5)).map(lambda rc: Layout(*rc))


def _heights(layout: Layout, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-0.2, 0.2, layout.n_actuators)


@settings(max_examples=40, deadline=None)
@given(layout=grids, seed=st.integers(0, 10_000))
def test_surface_passes_through_every_actuator_top(layout: Layout, seed: int) -> None:
    heights = _heights(layout, seed)
    for params in (PARAMS, DRAPED):
        shape = SurfaceShape(layout, params)
        xy = np.asarray(layout.actuator_positions)
        z, on_sheet = shape.height(xy[:, 0], xy[:, 1], heights)
        assert on_sheet.all()
        # to a nanometre: a height near zero carries round-off of the others (no relative test)
        np.testing.assert_allclose(z, heights, rtol=0.0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(layout=grids, seed=st.integers(0, 10_000), t=st.floats(0.01, 0.99))
def test_surface_is_continuous_across_module_boundaries(
    layout: Layout, seed: int, t: float
) -> None:
    heights = _heights(layout, seed)
    for params in (PARAMS, DRAPED):
        _check_continuity(SurfaceShape(layout, params), heights, t)


def _check_continuity(shape: SurfaceShape, heights: np.ndarray, t: float) -> None:
    # profiles with an exponent below 1 are continuous with an infinite slope at the
    # boundary ((4t)^0.6 at t = 1e-12 is 1e-7 of the sag): hence a very small step
    layout = shape.layout
    eps = 1e-12
    pitch = layout.pitch_m
    for c in range(1, layout.cols):  # vertical boundaries
        x = layout.x_min + c * pitch
        y = layout.y_max - t * layout.height_m
        left, _ = shape.height(x - eps, y, heights)
        right, _ = shape.height(x + eps, y, heights)
        assert abs(float(left) - float(right)) < 1e-7
    for r in range(1, layout.rows):  # horizontal boundaries
        y = layout.y_max - r * pitch
        x = layout.x_min + t * layout.width_m
        above, _ = shape.height(x, y + eps, heights)
        below, _ = shape.height(x, y - eps, heights)
        assert abs(float(above) - float(below)) < 1e-7


def test_raising_a_shared_actuator_changes_every_module_that_has_it() -> None:
    layout = Layout(2, 2)
    shape = SurfaceShape(layout, PARAMS)
    centres = np.asarray(layout.module_centers)
    level, _ = shape.height(centres[:, 0], centres[:, 1], np.zeros(9))
    raised = np.zeros(9)
    raised[4] = 0.1  # the centre actuator A4 is a corner of all four modules
    z, _ = shape.height(centres[:, 0], centres[:, 1], raised)
    assert np.all(z - level > 0.02)
    corner = np.zeros(9)
    corner[0] = 0.1  # A0 belongs to M0 only
    z, _ = shape.height(centres[:, 0], centres[:, 1], corner)
    assert z[0] - level[0] > 0.02
    np.testing.assert_allclose(z[1:], level[1:], atol=2e-3)  # only the sags' stretch term


def test_without_sag_the_modules_are_the_bilinear_patches() -> None:
    layout = Layout(2, 3)
    flat = SurfaceParams(inner_edge_sag_m=0, outer_edge_sag_m=0, interior_sag_m=0)
    shape = SurfaceShape(layout, flat)
    heights = _heights(layout, 3)
    rng = np.random.default_rng(0)
    for module in range(layout.n_modules):
        tl, tr, bl, br = (heights[a] for a in layout.actuators_of(module))
        cx, cy = layout.module_center(module)
        u, v = rng.uniform(0, 1, 2)
        x = cx - layout.pitch_m / 2 + u * layout.pitch_m
        y = cy + layout.pitch_m / 2 - v * layout.pitch_m
        expected = (1 - u) * (1 - v) * tl + u * (1 - v) * tr + (1 - u) * v * bl + u * v * br
        z, _ = shape.height(x, y, heights)
        assert float(z) == pytest.approx(expected, abs=1e-12)


def test_the_sheet_sags_below_the_corner_patch_and_tightens_when_stretched() -> None:
    layout = Layout(2, 2)
    shape = SurfaceShape(layout, PARAMS)
    flat = SurfaceShape(
        layout,
        PARAMS.model_copy(
            update={"inner_edge_sag_m": 0, "outer_edge_sag_m": 0, "interior_sag_m": 0}
        ),
    )
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-0.5, 0.5, (2, 500))
    heights = _heights(layout, 5)
    z, _ = shape.height(x, y, heights)
    patch, _ = flat.height(x, y, heights)
    assert np.all(z <= patch + 1e-12)
    level_sag = shape.sags(np.zeros(9))
    tilted_sag = shape.sags(0.3 * np.asarray(layout.actuator_positions)[:, 0])
    for level_part, tilted_part in zip(level_sag, tilted_sag, strict=True):
        assert np.all(tilted_part <= level_part + 1e-15)
    assert tilted_sag[2].max() < level_sag[2].max()


@settings(max_examples=30, deadline=None)
@given(layout=grids, seed=st.integers(0, 10_000))
def test_gradient_is_the_derivative_of_the_heights(layout: Layout, seed: int) -> None:
    rng = np.random.default_rng(seed)
    heights = _heights(layout, seed)
    shape = SurfaceShape(layout, PARAMS)
    # points well inside modules (the surface has creases on the boundaries)
    cols = rng.integers(0, layout.cols, 50)
    rows = rng.integers(0, layout.rows, 50)
    u, v = rng.uniform(0.05, 0.95, (2, 50))
    x = layout.x_min + (cols + u) * layout.pitch_m
    y = layout.y_max - (rows + v) * layout.pitch_m
    z, gx, gy, _ = shape.height_and_gradient(x, y, heights)
    d = 1e-6
    zx, _ = shape.height(x + d, y, heights)
    zy, _ = shape.height(x, y + d, heights)
    np.testing.assert_allclose((zx - z) / d, gx, atol=2e-4)
    np.testing.assert_allclose((zy - z) / d, gy, atol=2e-4)


def test_the_margin_droops_and_then_there_is_no_sheet() -> None:
    layout = Layout(2, 2)
    shape = SurfaceShape(layout, PARAMS)
    edge, on_edge = shape.height(0.5, 0.25, np.zeros(9))
    skirt, on_skirt = shape.height(0.5 + PARAMS.margin_m / 2, 0.25, np.zeros(9))
    _, beyond = shape.height(0.5 + PARAMS.margin_m + 0.01, 0.25, np.zeros(9))
    assert bool(on_edge) and bool(on_skirt) and not bool(beyond)
    assert float(skirt) == pytest.approx(float(edge) - PARAMS.margin_droop * PARAMS.margin_m / 2)


def test_wrong_number_of_heights_is_a_clear_error() -> None:
    shape = SurfaceShape(Layout(2, 2), PARAMS)
    with pytest.raises(Exception, match="expected 9 actuator heights"):
        shape.height(0.0, 0.0, np.zeros(4))


def test_fit_recovers_the_parameters_that_made_the_shapes() -> None:
    layout = Layout(2, 2)
    truth = SurfaceParams(
        inner_edge_sag_m=0.018,
        outer_edge_sag_m=0.004,
        interior_sag_m=0.009,
        edge_profile_exponent=0.8,
        interior_profile_exponent=0.6,
        stretch_gain=40.0,
        cross_stretch=0.5,
    )
    shape = SurfaceShape(layout, truth)
    rng = np.random.default_rng(2)
    samples = []
    for k in range(5):
        heights = rng.uniform(-0.15, 0.15, 9) * (k > 0)
        x, y = rng.uniform(-0.5, 0.5, (2, 200))
        z, _ = shape.height(x, y, heights)
        samples.append(ShapeSample(heights, np.column_stack([x, y, z]), f"s{k}"))
    search = ShapeSearch(
        edge_profile_exponent=(0.6, 0.8, 1.0),
        interior_profile_exponent=(0.6, 1.0),
        stretch_gain=(20.0, 40.0, 60.0),
        cross_stretch=(0.0, 0.5),
    )
    fit = fit_shape(layout, samples, search=search)
    assert fit.rmse_m < 1e-9
    assert fit.plane_rmse_m > 1e-3
    for name in ("inner_edge_sag_m", "outer_edge_sag_m", "interior_sag_m"):
        assert getattr(fit.params, name) == pytest.approx(getattr(truth, name), rel=1e-6)
    assert fit.params.stretch_gain == 40.0
    assert fit.params.edge_profile_exponent == 0.8


def test_parameter_files_round_trip_and_bad_files_are_named(tmp_path: Path) -> None:
    params = default_params()
    assert params.provenance, "the shipped parameters say how they were made"
    path = save_params(params, tmp_path / "p.yaml")
    assert load_params(path) == params
    bad = tmp_path / "bad.yaml"
    bad.write_text("inner_edge_sag_m: -1\n")
    with pytest.raises(ConfigError, match="inner_edge_sag_m"):
        load_params(bad)
    with pytest.raises(ConfigError, match="does not exist"):
        load_params(tmp_path / "missing.yaml")
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("sagginess: 3\n")
    with pytest.raises(ConfigError, match="sagginess"):
        load_params(unknown)


@pytest.mark.parametrize(
    "params",
    [
        PARAMS,
        PARAMS.model_copy(update={"edge_profile_exponent": 1.0, "interior_profile_exponent": 1.0}),
    ],
)
def test_point_by_point_and_vectorised_evaluations_agree(params: SurfaceParams) -> None:
    layout = Layout(3, 4)
    shape = SurfaceShape(layout, params)
    rng = np.random.default_rng(0)
    heights = rng.uniform(-0.2, 0.2, layout.n_actuators)
    rates = rng.uniform(-1.0, 1.0, layout.n_actuators)
    x = rng.uniform(-1.2, 1.2, 300)  # inside, on the skirt and off the sheet
    y = rng.uniform(-0.9, 0.9, 300)
    sags = shape.sags(heights)
    fast = shape.contact_planes(x, y, heights, sags, rates)
    few = shape.contact_planes_few(x, y, heights, sags, rates)
    for a, b in zip(fast, few, strict=True):
        np.testing.assert_allclose(a.astype(float), b.astype(float), atol=1e-12)
    # the rise is the bilinear interpolation of the rates: at an actuator, its own rate
    xy = np.asarray(layout.actuator_positions)
    *_, rise = shape.contact_planes(xy[:, 0], xy[:, 1], heights, sags, rates)
    np.testing.assert_allclose(rise, rates, atol=1e-12)


def _catenary(span: float, cloth: float, rise: float) -> tuple[np.ndarray, np.ndarray]:
    """The hanging cable by brute force: (s, z) from (0, 0) to (span, -rise), with its
    parameter and lowest point found by bisection, independently of the model's Newton."""

    def bisect(f: Callable[[float], float], lo: float, hi: float) -> float:
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if (f(mid) > 0) == (f(lo) > 0):
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    ratio = np.sqrt(cloth**2 - rise**2) / span
    x = bisect(lambda x: np.sinh(x) / x - ratio, 1e-6, 20.0)
    a = span / (2 * x)
    s0 = bisect(lambda s0: a * np.cosh((span - s0) / a) - a * np.cosh(s0 / a) + rise, -5.0, 5.0)
    s = np.linspace(0.0, span, 20001)
    return s, a * np.cosh((s - s0) / a) - a * np.cosh(s0 / a)


@pytest.mark.parametrize("rise", [0.0, 0.05, 0.1, 0.2, -0.15])
def test_the_catenary_sag_is_that_of_a_cable_of_the_cloths_length(rise: float) -> None:
    s, z = _catenary(0.5, 0.65, abs(rise))
    length = np.sum(np.hypot(np.diff(s), np.diff(z)))
    assert abs(length - 0.65) < 1e-6  # the brute-force cable is the cloth's length
    chord_mid = -abs(rise) / 2
    expected = chord_mid - float(np.interp(0.25, s, z))
    assert abs(float(catenary_mid_sag(0.5, 0.65, rise)) - expected) < 1e-6
    assert float(catenary_mid_sag(0.5, 0.65, rise)) == pytest.approx(
        float(catenary_mid_sag(0.5, 0.65, -rise)), abs=1e-12
    )


def test_a_cable_too_short_to_sag_is_taut_and_sag_falls_as_the_chord_grows() -> None:
    assert float(catenary_mid_sag(0.5, 0.5, 0.0)) == 0.0
    assert float(catenary_mid_sag(0.5, 0.6, 0.4)) == 0.0  # the chord (0.64 m) is longer
    sags = catenary_mid_sag(0.5, 0.65, np.linspace(0.0, 0.4, 9))
    assert np.all(np.diff(sags) < 0.0)


@pytest.mark.parametrize("slack", [1.05, 1.2, 1.3, 1.6])
def test_the_surfaces_table_of_catenary_depths_is_the_catenary(slack: float) -> None:
    """SurfaceShape interpolates a table of catenary_mid_sag (one call instead of Newton's
    iterations every step): within 1e-6 m of it from level to past the taut rise."""
    rises, depths = catenary_sag_table(0.5, slack * 0.5)
    taut = math.sqrt((slack * 0.5) ** 2 - 0.25)
    assert rises[0] == 0.0 and rises[-1] == pytest.approx(taut) and depths[-1] == 0.0
    rise = np.linspace(0.0, 1.5 * taut, 20001)
    exact = catenary_mid_sag(0.5, slack * 0.5, rise)
    assert np.max(np.abs(np.interp(rise, rises, depths) - exact)) < 1e-6
    shape = SurfaceShape(Layout(1, 1), DRAPED.model_copy(update={"slack_ratio": slack}))
    heights = np.array([0.1, -0.05, 0.0, 0.2])  # rises of either sign
    sag_h, sag_v, _ = shape.sags(heights)
    grid = shape.corner_grid(heights)
    np.testing.assert_allclose(
        sag_h, catenary_mid_sag(0.5, slack * 0.5, grid[:, 1:] - grid[:, :-1]), atol=1e-6
    )
    np.testing.assert_allclose(
        sag_v, catenary_mid_sag(0.5, slack * 0.5, grid[1:, :] - grid[:-1, :]), atol=1e-6
    )


def test_a_level_draped_platform_hangs_as_the_catenary_of_its_cloth() -> None:
    layout = Layout(2, 2)
    shape = SurfaceShape(layout, DRAPED)
    level = np.zeros(layout.n_actuators)
    s, z = _catenary(0.5, 0.65, 0.0)
    expected = -float(z.min())  # 0.184 m: the fabric's draped boundaries hang 0.187 m
    assert expected == pytest.approx(0.184, abs=0.001)
    for x, y in ((-0.25, 0.5), (0.25, 0.0), (0.0, -0.25), (0.5, 0.25)):  # boundary midpoints
        height, _ = shape.height(x, y, level)
        assert float(height) == pytest.approx(-expected, abs=1e-9)
    # along a boundary, the parabola through the catenary's mid-span depth stays near it
    along = np.linspace(-0.5, 0.0, 201)
    heights, _ = shape.height(along, np.full_like(along, 0.5), level)
    cable = np.interp(along + 0.5, s, z)
    assert np.max(np.abs(heights - cable)) < 0.007


@pytest.mark.parametrize("raise_m", [0.05, 0.1, 0.2])
def test_raising_one_end_of_a_boundary_moves_its_lowest_point_away_as_the_catenary_does(
    raise_m: float,
) -> None:
    layout = Layout(2, 2)
    shape = SurfaceShape(layout, DRAPED)
    heights = np.zeros(layout.n_actuators)
    heights[0] = raise_m  # A0, at (-0.5, 0.5): the top boundary of M0 runs from it to A1
    x = np.linspace(-0.5, 0.0, 5001)
    z, _ = shape.height(x, np.full_like(x, 0.5), heights)
    lowest = float(x[np.argmin(z)]) + 0.5  # from A0
    s, cable = _catenary(0.5, 0.65, raise_m)  # from the raised end down to the other
    expected = float(s[np.argmin(cable)])
    assert expected > 0.25 + 0.01  # the geometry: away from the raised end
    assert abs(lowest - expected) < 0.006  # within 1.2 % of the span

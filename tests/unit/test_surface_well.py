"""Where the surface's well lies under a tilt (mantagrid.surface.well), against the closed
form of a parabolic well, and the surface tuning's feedforward against the shipped surface."""

from __future__ import annotations

import math

import pytest

from mantagrid.errors import ConfigError
from mantagrid.runtime.tuning import sheet_tuning
from mantagrid.surface.params import SurfaceParams, default_params
from mantagrid.surface.well import well_bottom_offset, well_shift_per_rad

PITCH = 0.5
SAG = 0.1
PARABOLIC = default_params().model_copy(
    update={
        "slack_ratio": None,
        "inner_edge_sag_m": 0.0,
        "outer_edge_sag_m": 0.0,
        "interior_sag_m": SAG,
        "stretch_gain": 0.0,
        "cross_stretch": 0.0,
        "edge_profile_exponent": 1.0,
        "interior_profile_exponent": 1.0,
    }
)
"""Straight boundaries and an interior bump of exponent 1: along the module's centre line
the surface is ``tan(t) x - SAG (1 - 4 x^2 / p^2)``, whose lowest point lies at
``x = -tan(t) p^2 / (8 SAG)``."""


@pytest.mark.parametrize("tilt", [0.0, 0.02, 0.1, 0.2, 0.3])
def test_the_well_of_a_parabolic_module_moves_as_the_closed_form_says(tilt: float) -> None:
    expected = math.tan(tilt) * PITCH**2 / (8 * SAG)
    assert well_bottom_offset(PARABOLIC, tilt, PITCH) == pytest.approx(expected, abs=1e-9)


def test_a_level_module_holds_its_well_at_the_centre_and_a_tilt_moves_it_downhill() -> None:
    params = default_params()
    assert well_bottom_offset(params, 0.0) == pytest.approx(0.0, abs=1e-9)
    offsets = [well_bottom_offset(params, t) for t in (0.05, 0.1, 0.2, 0.3)]
    assert all(o > 0.0 for o in offsets)  # towards the lowered side
    assert offsets == sorted(offsets)


def test_the_surface_tuning_feeds_forward_the_surface_s_own_well() -> None:
    tuning = sheet_tuning("draped", "surface")
    shift = well_shift_per_rad(default_params())
    for name, gains in tuning["object_gains"].items():
        assert gains["well_shift_m_per_rad"] == pytest.approx(shift, abs=0.002), name
        # the platform's own tilt limit: both sides of a module a full stroke apart
        assert gains["max_tilt_rad"] == pytest.approx(math.atan(2 * 0.2 / PITCH), abs=1e-4)
        for tilt, offset in gains["well_curve"]:
            assert offset == pytest.approx(well_bottom_offset(default_params(), tilt), abs=1e-3)


def test_bad_tilts_are_refused() -> None:
    with pytest.raises(ConfigError):
        well_bottom_offset(default_params(), -0.1)
    with pytest.raises(ConfigError):
        well_shift_per_rad(default_params(), tilt_rad=0.0)


def test_the_static_workspace_of_a_parabolic_module_ends_where_the_full_stroke_puts_its_well() -> (
    None
):
    from mantagrid.surface.well import distance_to_workspace, reachable_well_bottoms

    deep = PARABOLIC.model_copy(update={"interior_sag_m": 0.2})
    bottoms = reachable_well_bottoms(deep, PITCH, stroke_m=0.2, steps=9)
    # the steepest plane a stroke of 0.2 m allows on one axis: slope 0.8
    farthest = 0.8 * PITCH**2 / (8 * 0.2)
    assert abs(bottoms[:, 0]).max() == pytest.approx(farthest, abs=0.005)
    assert distance_to_workspace(bottoms, (0.0, 0.0)) == pytest.approx(0.0, abs=1e-9)
    assert distance_to_workspace(bottoms, (0.2, 0.0)) > 0.2 - farthest - 0.005


def test_a_twist_alone_keeps_the_well_at_the_centre_and_with_a_tilt_draws_it_to_the_corner() -> (
    None
):
    from mantagrid.surface.well import diagonal_well_bottom

    params = default_params()
    # the twist lowers both corners of a diagonal alike: by symmetry the well stays put
    assert diagonal_well_bottom(params, 0.0, 0.1) == pytest.approx(0.0, abs=1e-6)
    # the plane tilted towards (+, +) moves it that way; the twist moves it further
    offsets = [diagonal_well_bottom(params, 0.4, t) for t in (0.0, 0.05, 0.1, 0.15)]
    assert offsets[0] > 0.05
    assert offsets == sorted(offsets) and offsets[-1] > offsets[0] + 0.03
    # with no twist the diagonal's lowest point is the plane's
    plane_alone = _lowest_point_of_the_module(params, 0.4)
    assert offsets[0] == pytest.approx(plane_alone, abs=0.003)


def _lowest_point_of_the_module(params: SurfaceParams, tilt: float) -> float:
    """The lowest point of the whole module (a 2-D search, not the diagonal's) under the
    plane tilted by ``tilt`` about both axes, its mean offset along the two axes."""
    import numpy as np

    from mantagrid.layout import Layout
    from mantagrid.surface.shape import SurfaceShape

    layout = Layout(1, 1, pitch_m=PITCH)
    corners = layout.actuator_positions
    heights = np.clip(-math.tan(tilt) * (corners[:, 0] + corners[:, 1]), -0.2, 0.2)
    xs = np.linspace(-0.25, 0.25, 501)
    z = np.asarray(SurfaceShape(layout, params).sample(xs, xs, heights))
    row, col = np.unravel_index(int(np.nanargmin(z)), z.shape)
    return float(xs[col] + xs[row]) / 2


def test_the_surface_tuning_twists_as_the_surface_s_diagonal_well_says() -> None:
    from mantagrid.surface.well import diagonal_well_bottom

    tuning = sheet_tuning("draped", "surface")
    for name, gains in tuning["object_gains"].items():
        curve = gains["twist_curve"]
        assert curve[0][1] == 0.0, name
        for offset, twist in curve:
            expected = diagonal_well_bottom(default_params(), gains["max_tilt_rad"], twist)
            assert offset == pytest.approx(expected, abs=1e-3), name


def test_bad_twists_are_refused() -> None:
    from mantagrid.surface.well import diagonal_well_bottom, twist_curve

    with pytest.raises(ConfigError, match="twist"):
        diagonal_well_bottom(default_params(), 0.2, -0.01)
    with pytest.raises(ConfigError, match="twists"):
        twist_curve(default_params(), 0.2, (0.1, 0.05))


def test_the_twist_extends_the_static_workspace_towards_the_corners() -> None:
    from mantagrid.surface.well import distance_to_workspace, reachable_well_bottoms

    plane = reachable_well_bottoms(default_params(), steps=9)
    twisted = reachable_well_bottoms(default_params(), steps=9, twists_m=(0.0, 0.1, 0.15))
    assert len(twisted) == 5 * len(plane)  # each plane with no twist and two of either sign
    corner = (0.17, -0.17)
    assert distance_to_workspace(plane, corner) > 0.03  # no plane gets the well there
    assert distance_to_workspace(twisted, corner) < distance_to_workspace(plane, corner) - 0.02
    # the planes are among the twisted shapes: nothing the plane reaches is lost
    assert distance_to_workspace(twisted, (0.1, 0.0)) <= distance_to_workspace(plane, (0.1, 0.0))
    with pytest.raises(ConfigError, match="twists"):
        reachable_well_bottoms(default_params(), steps=3, twists_m=(-0.1,))

"""The geometric PID position controller, checked against first principles."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mantagrid.control.position import (
    DEFAULT_GAINS,
    Z0_M,
    PositionController,
    PositionGains,
    gains_for,
    plane_normal,
    tilt_commands,
    well_shift_per_rad,
)
from mantagrid.errors import ConfigError, ControlError
from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE

NO_DITHER = PositionGains(dither_m=0.0)
angles = st.floats(min_value=-0.6, max_value=0.6)


def _corners(layout: Layout, module: int) -> np.ndarray:
    cx, cy = layout.module_center(module)
    return np.array(
        [(x - cx, y - cy) for x, y in (layout.actuator_xy(a) for a in layout.actuators_of(module))]
    )


def _fit_plane(xy: np.ndarray, z: np.ndarray) -> tuple[float, float, float]:
    """Least-squares plane z = gx x + gy y + c through the points."""
    design = np.column_stack([xy[:, 0], xy[:, 1], np.ones(len(xy))])
    (gx, gy, c), *_ = np.linalg.lstsq(design, z, rcond=None)
    return float(gx), float(gy), float(c)


@given(theta_zx=angles, theta_zy=angles)
def test_commanded_heights_lie_on_the_plane(theta_zx: float, theta_zy: float) -> None:
    layout = Layout.from_grid("2x2")
    corners = _corners(layout, 3)
    commands = tilt_commands(theta_zx, theta_zy, corners)
    n = np.array(plane_normal(theta_zx, theta_zy))
    for (x, y), a in zip(corners, commands, strict=True):
        # the actuator top (x, y, z0 - a) satisfies n . (r - r0) = 0 with r0 = (0, 0, z0)
        point = np.array([x, y, Z0_M - a]) - np.array([0.0, 0.0, Z0_M])
        assert abs(float(n @ point)) < 1e-12
    # and the four commands are coplanar (a plane through four points has zero residual)
    gx, gy, c = _fit_plane(corners, commands)
    assert np.allclose(corners @ np.array([gx, gy]) + c, commands, atol=1e-12)


def test_level_plane_gives_zero_commands() -> None:
    layout = Layout.from_grid("1x1")
    assert np.allclose(tilt_commands(0.0, 0.0, _corners(layout, 0)), 0.0)


def test_z0_cancels_out() -> None:
    layout = Layout.from_grid("1x1")
    corners = _corners(layout, 0)
    a = tilt_commands(0.2, -0.1, corners, z0_m=1.5)
    b = tilt_commands(0.2, -0.1, corners, z0_m=0.3)
    assert np.allclose(a, b)


@settings(max_examples=200)
@given(
    px=st.floats(-0.2, 0.2),
    py=st.floats(-0.2, 0.2),
    tx=st.floats(-0.2, 0.2),
    ty=st.floats(-0.2, 0.2),
    module=st.integers(0, 8),
)
def test_tilt_accelerates_the_object_towards_the_target(
    px: float, py: float, tx: float, ty: float, module: int
) -> None:
    """On a rigid plane through the commanded actuator tops, gravity pulls the object
    (acceleration −g ∇h) towards the target."""
    layout = Layout.from_grid("3x3")
    cx, cy = layout.module_center(module)
    position, target = (cx + px, cy + py), (cx + tx, cy + ty)
    if math.hypot(tx - px, ty - py) < 1e-3:
        return
    controller = PositionController(layout, module, NO_DITHER)
    step = controller.step(position, target)
    corners = controller.corners_xy
    heights = np.array([step.commands[a] for a in controller.actuators])
    gx, gy, _ = _fit_plane(corners, heights)
    acceleration = -9.81 * np.array([gx, gy])
    assert float(acceleration @ np.array([tx - px, ty - py])) > 0.0


def test_only_the_modules_own_actuators_are_commanded() -> None:
    layout = Layout.from_grid("3x3")
    controller = PositionController(layout, 4, NO_DITHER)
    step = controller.step((0.0, 0.0), (0.1, 0.1))
    assert set(step.commands) == set(layout.actuators_of(4))


@settings(max_examples=100)
@given(
    dither=st.floats(0.0, 0.05),
    px=st.floats(-1.0, 1.0),
    py=st.floats(-1.0, 1.0),
    seed=st.integers(0, 1000),
)
def test_commands_respect_stroke_and_dither_bounds(
    dither: float, px: float, py: float, seed: int
) -> None:
    layout = Layout.from_grid("2x2")
    gains = PositionGains(dither_m=dither, max_tilt_rad=math.radians(60))
    noisy = PositionController(layout, 0, gains, seed=seed)
    clean = PositionController(
        layout, 0, PositionGains(dither_m=0.0, max_tilt_rad=gains.max_tilt_rad)
    )
    for _ in range(5):
        a = noisy.step((px, py), (0.0, 0.0))
        b = clean.step((px, py), (0.0, 0.0))
        for actuator in a.commands:
            assert -0.2 <= a.commands[actuator] <= 0.2
            raw = tilt_commands(b.theta_zx, b.theta_zy, clean.corners_xy)[
                clean.actuators.index(actuator)
            ]
            # within dither of the noise-free plane, unless the stroke clipped it
            clipped = float(np.clip(raw, -0.2, 0.2))
            assert abs(a.commands[actuator] - clipped) <= dither + 1e-12


def test_dither_is_seeded_and_nonzero() -> None:
    layout = Layout.from_grid("1x1")
    gains = PositionGains(dither_m=0.01, kp=0.0, ki=0.0, kd=0.0)
    a = PositionController(layout, 0, gains, seed=3).step((0, 0), (0, 0)).commands
    b = PositionController(layout, 0, gains, seed=3).step((0, 0), (0, 0)).commands
    c = PositionController(layout, 0, gains, seed=4).step((0, 0), (0, 0)).commands
    assert a == b and a != c
    assert all(0 < abs(v) <= 0.01 for v in a.values())


def test_tilt_saturates_at_max_and_integral_does_not_wind_up() -> None:
    layout = Layout.from_grid("1x1")
    gains = PositionGains(kp=1.0, ki=2.0, kd=0.0, dither_m=0.0, max_tilt_rad=0.2)
    controller = PositionController(layout, 0, gains)
    for _ in range(200):  # a large persistent error saturates the output
        step = controller.step((0.0, 0.0), (1.0, 0.0))
        assert abs(step.theta_zx) <= 0.2 + 1e-12
    assert step.saturated
    # conditional integration: the integral stopped growing while saturated, so after the
    # error reverses the tilt reverses within a few steps, not after hundreds
    reversed_after = next(
        n for n in range(1, 50) if controller.step((0.0, 0.0), (-0.05, 0.0)).theta_zx > 0
    )
    assert reversed_after < 10


def test_integral_is_clamped() -> None:
    layout = Layout.from_grid("1x1")
    gains = PositionGains(
        kp=0.0, ki=1.0, kd=0.0, dither_m=0.0, integral_limit_rad=0.05, max_tilt_rad=1.0
    )
    controller = PositionController(layout, 0, gains)
    for _ in range(500):
        step = controller.step((0.0, 0.0), (0.1, 0.0))
    assert abs(step.theta_zx) == pytest.approx(0.05)


def test_derivative_on_measurement_gives_no_kick_on_a_new_target() -> None:
    layout = Layout.from_grid("1x1")
    gains = PositionGains(kp=0.0, ki=0.0, kd=5.0, dither_m=0.0)
    controller = PositionController(layout, 0, gains)
    controller.step((0.0, 0.0), (0.0, 0.0))
    step = controller.step((0.0, 0.0), (0.2, 0.2))  # target jumps, object still
    assert step.theta_zx == 0.0 and step.theta_zy == 0.0


def test_derivative_brakes_a_moving_object() -> None:
    """An object moving towards +x with zero position error: the tilt rises on the side it
    moves towards (acceleration against the motion)."""
    layout = Layout.from_grid("1x1")
    gains = PositionGains(kp=0.0, ki=0.0, kd=1.0, dither_m=0.0, derivative_filter_s=0.0)
    controller = PositionController(layout, 0, gains)
    controller.step((-0.01, 0.0), (0.0, 0.0))
    step = controller.step((0.0, 0.0), (0.0, 0.0))
    assert step.theta_zx > 0  # raises +x actuators: downhill is −x, against the motion


def test_every_catalogue_object_has_default_gains() -> None:
    assert set(DEFAULT_GAINS) == set(CATALOGUE)
    assert gains_for("no-such-object") == gains_for("sphere")


@pytest.mark.parametrize(
    "kwargs",
    [{"kp": -1.0}, {"ki": math.nan}, {"max_tilt_rad": 0.0}, {"max_tilt_rad": 2.0}],
)
def test_bad_gains_are_refused(kwargs: dict[str, float]) -> None:
    with pytest.raises(ConfigError, match=next(iter(kwargs))):
        PositionGains(**kwargs)


def test_unknown_module_is_refused() -> None:
    from mantagrid.errors import LayoutError

    with pytest.raises(LayoutError):
        PositionController(Layout.from_grid("2x2"), 4)


def _rest_of_a_point_load(span: float, length: float, rise: float) -> float:
    """Brute force: where a point load rests on an inextensible string of ``length`` hung
    from (0, 0) and (span, rise): the lowest point of the set the string can reach."""
    xs = np.linspace(0.0, span, 20001)
    lowest: list[float] = []
    for x in xs:
        low, high = -2.0 * length, min(0.0, rise)  # bisection on the string's length at x
        for _ in range(60):
            mid = 0.5 * (low + high)
            used = math.hypot(x, mid) + math.hypot(span - x, rise - mid)
            low, high = (mid, high) if used > length else (low, mid)
        lowest.append(high)
    return float(xs[int(np.argmin(lowest))])


@pytest.mark.parametrize("slack", [1.1, 1.3])
def test_the_well_moves_as_a_point_load_on_a_slack_cloth(slack: float) -> None:
    span = 0.5
    tilt = 0.05  # rad: one support raised by span * tan(tilt)
    rise = span * math.tan(tilt)
    level = _rest_of_a_point_load(span, slack * span, 0.0)
    raised = _rest_of_a_point_load(span, slack * span, rise)
    assert level == pytest.approx(span / 2, abs=1e-4)
    # raising the far support moves the rest point away from it (towards x = 0)
    shift = level - raised
    assert shift == pytest.approx(well_shift_per_rad(slack, span) * tilt, rel=0.02)


def test_a_taut_sheet_has_no_well_and_bad_geometry_is_refused() -> None:
    assert well_shift_per_rad(1.0, 0.5) == math.inf
    assert well_shift_per_rad(1.2, 0.5) > well_shift_per_rad(
        1.3, 0.5
    )  # a shallower well moves further
    with pytest.raises(ControlError):
        well_shift_per_rad(0.9, 0.5)
    with pytest.raises(ControlError):
        well_shift_per_rad(1.2, 0.0)


def test_the_well_feedforward_tilts_towards_an_off_centre_target_and_not_at_the_centre() -> None:
    layout = Layout(2, 2)
    gains = PositionGains(dither_m=0.0, kp=0.0, ki=0.0, kd=0.0, well_shift_m_per_rad=0.3)
    cx, cy = layout.module_center(3)
    centred = PositionController(layout, 3, gains)
    step = centred.step((cx, cy), (cx, cy))
    assert (step.theta_zx, step.theta_zy) == (0.0, 0.0)
    controller = PositionController(
        layout, 3, gains.model_copy(update={"max_tilt_rate_rad_s": 10.0})
    )
    step = controller.step((cx, cy), (cx + 0.03, cy - 0.03))
    # the well's bottom goes under the target: the +x corners lower, the -y corners lower
    assert step.theta_zx == pytest.approx(-0.1)
    assert step.theta_zy == pytest.approx(0.1)
    commands = controller.plane_commands(step.theta_zx, step.theta_zy)
    corners = _corners(layout, 3)
    lowest = corners[int(np.argmin(commands))]
    assert lowest[0] > 0 and lowest[1] < 0


def test_the_draped_tuning_feeds_forward_the_fitted_sheets_well() -> None:
    from mantagrid.configuration import read_yaml
    from mantagrid.layout import DEFAULT_PITCH_M
    from mantagrid.runtime.tuning import tuned_reach_config

    fitted = Path(__file__).parents[2] / "src/mantagrid/data/fabric-draped-fitted.yaml"
    slack = float(read_yaml(fitted, "fabric")["config"]["fabric"]["slack_ratio"])
    expected = well_shift_per_rad(slack, DEFAULT_PITCH_M)
    config = tuned_reach_config("draped")
    for name in CATALOGUE:
        assert config.gains_for(name).well_shift_m_per_rad == pytest.approx(expected, abs=5e-4)
    assert tuned_reach_config("taut").gains_for("sphere").well_shift_m_per_rad == 0.0


def test_the_well_curve_feeds_forward_the_tilt_it_gives_for_the_offset() -> None:
    curve = [(0.1, 0.05), (0.3, 0.2)]
    layout = Layout(1, 1)
    controller = PositionController(layout, 0, PositionGains(well_curve=curve, kp=0.0))
    assert controller.well_feedforward((0.05, -0.2)) == pytest.approx((0.1, -0.3))
    assert controller.well_feedforward((0.125, 0.0)) == pytest.approx((0.2, 0.0))  # between
    assert controller.well_feedforward((-0.025, 0.24)) == pytest.approx((-0.05, 0.3))  # beyond
    with pytest.raises(ValueError, match="well_curve"):
        PositionGains(well_curve=[(0.1, 0.05), (0.08, 0.1)])
    with pytest.raises(ValueError, match="well_curve"):
        PositionGains(well_curve=[(0.1, 0.0)])


def test_the_twist_lowers_the_target_s_diagonal_and_raises_the_other() -> None:
    curve = [(0.1, 0.0), (0.2, 0.1)]
    layout = Layout(1, 1)
    controller = PositionController(layout, 0, PositionGains(twist_curve=curve, dither_m=0.0))
    assert controller.twist_feedforward((0.05, 0.15)) == 0.0  # nearer the centre on one axis
    assert controller.twist_feedforward((0.15, 0.18)) == pytest.approx(0.05)  # the smaller
    assert controller.twist_feedforward((-0.15, 0.16)) == pytest.approx(-0.05)
    assert controller.twist_feedforward((0.24, -0.24)) == pytest.approx(-0.1)  # beyond
    flat = controller.plane_commands(0.0, 0.0, 0.05)
    signs = [math.copysign(1.0, x * y) for x, y in controller.corners_xy]
    # the (+, +) and (-, -) corners down by the twist, the other two up: the mean unchanged
    assert list(flat) == pytest.approx([-0.05 * s for s in signs])
    assert sum(flat) == pytest.approx(0.0)
    step = controller.step((0.15, 0.18), (0.15, 0.18))  # at the target: the plane level
    assert step.twist_m == pytest.approx(0.05)
    corner = max(range(4), key=lambda i: controller.corners_xy[i][0] + controller.corners_xy[i][1])
    assert step.commands[controller.actuators[corner]] == pytest.approx(-0.05)
    assert PositionController(layout, 0).twist_feedforward((0.2, 0.2)) == 0.0  # no curve


def test_a_twist_curve_must_start_at_the_plane_s_reach_and_increase() -> None:
    with pytest.raises(ValueError, match="twist_curve"):
        PositionGains(twist_curve=[(0.1, 0.05)])
    with pytest.raises(ValueError, match="twist_curve"):
        PositionGains(twist_curve=[(0.1, 0.0), (0.09, 0.05)])
    with pytest.raises(ValueError, match="twist_curve"):
        PositionGains(twist_curve=[(0.1, 0.0), (0.2, 0.0)])

"""First-principles behaviour of the MuJoCo-free mock backend (mantagrid.platform.mock)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest

from mantagrid.errors import ConfigError, PlatformError
from mantagrid.layout import Layout
from mantagrid.objects import get_object, with_name
from mantagrid.platform.base import (
    ActuatorLimits,
    FloatArray,
    Observation,
    PlacedObject,
    Scene,
    commands_from_mapping,
)
from mantagrid.platform.mock import MockConfig, MockPlatform
from mantagrid.platform.tracking import TrackerConfig

LAYOUT = Layout(2, 2, pitch_m=0.5)
REST = ActuatorLimits().rest_height_m


def one_object(x: float, y: float, name: str = "sphere", yaw: float = 0.0, seed: int = 0) -> Scene:
    return Scene((PlacedObject(get_object(name), x, y, yaw),), seed=seed)


def run(platform: MockPlatform, commands: FloatArray, periods: int) -> list[Observation]:
    return [platform.apply(commands) for _ in range(periods)]


def x_ramp(layout: Layout, drop_m: float) -> FloatArray:
    """A plane falling by ``drop_m`` per pitch towards +x."""
    xs = layout.actuator_positions[:, 0]
    return np.asarray(-drop_m * xs / layout.pitch_m, dtype=float)


def plane_gradient(points: FloatArray, heights: FloatArray) -> FloatArray:
    """Least-squares gradient (dh/dx, dh/dy) of the plane through the points."""
    design = np.column_stack([points, np.ones(len(points))])
    coef, *_ = np.linalg.lstsq(design, heights, rcond=None)
    return np.asarray(coef[:2], dtype=float)


# ---------------------------------------------------------------------------- clock and basics


def test_time_advances_and_resets() -> None:
    platform = MockPlatform(LAYOUT, control_period_s=0.025)  # not a multiple of the step
    obs = platform.reset(one_object(0.0, 0.0))
    assert obs.time_s == 0.0
    times = [o.time_s for o in run(platform, platform.level(), 8)]
    assert times == pytest.approx([0.025 * (k + 1) for k in range(8)], abs=1e-12)
    assert platform.reset(one_object(0.0, 0.0)).time_s == 0.0


def test_reset_observation() -> None:
    platform = MockPlatform(LAYOUT)
    scene = Scene(
        (
            PlacedObject(get_object("egg"), -0.25, 0.25, yaw_rad=math.pi / 2),
            PlacedObject(get_object("cube"), 0.25, -0.25),
        )
    )
    obs = platform.reset(scene)
    assert list(obs.objects) == ["egg", "cube"]
    egg = obs.pose("egg")
    assert egg.valid and egg.timestamp_s == 0.0
    assert egg.position == pytest.approx([-0.25, 0.25, REST + get_object("egg").half_height_m])
    half = math.sqrt(0.5)
    assert egg.quaternion == pytest.approx([half, 0.0, 0.0, half])
    assert obs.pose("cube").quaternion == pytest.approx([1.0, 0.0, 0.0, 0.0])
    assert obs.actuator_heights.shape == (9,)
    assert np.all(obs.actuator_heights == 0.0)
    assert np.all(obs.applied_commands == 0.0)
    assert obs.events == ()
    truth = platform.true_positions()
    assert set(truth) == {"egg", "cube"}
    assert truth["egg"] == pytest.approx(egg.position)


def test_true_positions_before_reset_and_config_is_strict() -> None:
    with pytest.raises(PlatformError):
        MockPlatform(LAYOUT).true_positions()
    with pytest.raises(ConfigError):
        MockConfig(unknown_setting=1)  # type: ignore[call-arg]
    with pytest.raises(ConfigError):
        MockConfig(timestep_s=0.0)
    # describe() (a run folder's record of the backend) gives back the config in use
    config = MockConfig(
        fabric_margin_m=0.25, drag_per_s=3.0, tracker=TrackerConfig(noise_std_m=0.004)
    )
    assert MockConfig(**MockPlatform(LAYOUT, config).describe()["mock"]) == config


def test_actuators_follow_a_first_order_lag() -> None:
    tau = 0.05
    platform = MockPlatform(LAYOUT, MockConfig(actuator_time_constant_s=tau))
    platform.reset(Scene())
    target = commands_from_mapping(platform, {4: 0.1})
    for k in range(1, 5):
        obs = platform.apply(target)
        expected = 0.1 * (1 - math.exp(-k * platform.control_period_s / tau))
        assert obs.actuator_heights[4] == pytest.approx(expected, rel=1e-9)
        assert np.all(obs.actuator_heights[[0, 1, 2, 3, 5, 6, 7, 8]] == 0.0)
    instant = MockPlatform(LAYOUT, MockConfig(actuator_time_constant_s=0.0))
    instant.reset(Scene())
    assert instant.apply(target).actuator_heights[4] == 0.1


# ---------------------------------------------------------------------------- the surface


def test_surface_is_bilinear_and_continuous() -> None:
    layout = Layout(3, 4, pitch_m=0.4)
    platform = MockPlatform(layout, MockConfig(actuator_time_constant_s=0.0))
    platform.reset(Scene())
    rng = np.random.default_rng(7)
    commands = rng.uniform(-0.15, 0.15, layout.n_actuators)
    platform.apply(commands)
    for a in range(layout.n_actuators):
        x, y = layout.actuator_xy(a)
        assert platform.surface_height(x, y) == pytest.approx(REST + commands[a], abs=1e-12)
    for m in range(layout.n_modules):
        x, y = layout.module_center(m)
        corners = commands[list(layout.actuators_of(m))]
        assert platform.surface_height(x, y) == pytest.approx(REST + corners.mean(), abs=1e-12)
    # continuous across every interior boundary, along its whole length
    eps = 1e-9
    for c in range(1, layout.cols):
        x = layout.x_min + c * layout.pitch_m
        for y in np.linspace(-layout.height_m / 2, layout.height_m / 2, 17):
            left = platform.surface_height(x - eps, y)
            right = platform.surface_height(x + eps, y)
            assert left == pytest.approx(right, abs=1e-6)
    for r in range(1, layout.rows):
        y = layout.y_max - r * layout.pitch_m
        for x in np.linspace(layout.x_min, -layout.x_min, 17):
            above = platform.surface_height(x, y + eps)
            below = platform.surface_height(x, y - eps)
            assert above == pytest.approx(below, abs=1e-6)


def test_surface_gradient_of_a_plane() -> None:
    platform = MockPlatform(LAYOUT, MockConfig(actuator_time_constant_s=0.0))
    platform.reset(Scene())
    platform.apply(x_ramp(LAYOUT, 0.1))
    for x, y in [(-0.3, 0.2), (0.1, -0.4), (0.0, 0.0)]:
        assert platform.surface_gradient(x, y) == pytest.approx((-0.2, 0.0), abs=1e-12)
    # on the fabric margin the fabric is flat outwards
    assert platform.surface_gradient(0.55, 0.0) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert platform.surface_height(0.55, 0.0) == pytest.approx(platform.surface_height(0.5, 0.0))


# ---------------------------------------------------------------------------- objects


def test_level_surface_keeps_objects_still() -> None:
    platform = MockPlatform(LAYOUT)
    scene = Scene(
        tuple(
            PlacedObject(get_object(name), x, y)
            for name, (x, y) in zip(
                ["sphere", "cube", "egg", "apple"],
                [(-0.25, 0.25), (0.25, 0.25), (-0.25, -0.25), (0.3, -0.3)],
                strict=True,
            )
        )
    )
    start = platform.reset(scene)
    observations = run(platform, platform.level(), 50)  # 5 s
    assert observations[-1].time_s == pytest.approx(5.0)
    for name, pose in start.objects.items():
        moved = np.linalg.norm(observations[-1].pose(name).position - pose.position)
        assert moved < 1e-3
        assert np.linalg.norm(platform.true_positions()[name] - pose.position) < 1e-3
    assert all(o.events == () for o in observations)


def test_slope_below_static_threshold_keeps_an_object_at_rest() -> None:
    config = MockConfig(static_slope=0.02)
    platform = MockPlatform(LAYOUT, config)
    start = platform.reset(one_object(-0.25, 0.0))
    run(platform, x_ramp(LAYOUT, 0.005), 20)  # slope 0.01
    assert np.linalg.norm(platform.true_positions()["sphere"][:2] - start.pose("sphere").xy) == 0.0
    run(platform, x_ramp(LAYOUT, 0.02), 3)  # slope 0.04: it goes
    assert platform.true_positions()["sphere"][0] > -0.25 + 0.01


# Raise the two actuators on one side of M0 (A0, A1, A3, A4) by 0.1 m and lower the others.
TILTS = {
    "left side up": (0, 3),
    "right side up": (1, 4),
    "top side up": (0, 1),
    "bottom side up": (3, 4),
}


@pytest.mark.parametrize("raised", list(TILTS.values()), ids=list(TILTS))
def test_tilted_module_sends_an_object_downhill(raised: tuple[int, int]) -> None:
    platform = MockPlatform(LAYOUT)
    start_xy = np.array(LAYOUT.module_center(0))
    platform.reset(one_object(*start_xy))
    commands = np.full(LAYOUT.n_actuators, -0.1)
    commands[list(raised)] = 0.1
    corners = list(LAYOUT.actuators_of(0))
    gradient = plane_gradient(LAYOUT.actuator_positions[corners], commands[corners])
    descent = -gradient / np.linalg.norm(gradient)

    obs = run(platform, commands, 2)[-1]
    moved = np.array(obs.pose("sphere").xy) - start_xy
    assert np.linalg.norm(moved) > 0.02
    cos_angle = float(moved @ descent / np.linalg.norm(moved))
    assert math.degrees(math.acos(min(1.0, cos_angle))) < 10.0
    # still on M0, resting on the surface
    truth = platform.true_positions()["sphere"]
    assert LAYOUT.module_at(truth[0], truth[1]) == 0
    expected_z = platform.surface_height(truth[0], truth[1]) + get_object("sphere").half_height_m
    assert truth[2] == pytest.approx(expected_z)


def test_a_diagonal_tilt_sends_an_object_along_the_diagonal() -> None:
    platform = MockPlatform(LAYOUT, MockConfig(static_slope=0.0))
    platform.reset(one_object(0.0, 0.0))
    # a plane rising towards the top-left corner
    xs, ys = LAYOUT.actuator_positions[:, 0], LAYOUT.actuator_positions[:, 1]
    commands = 0.1 * (ys - xs)
    obs = run(platform, commands, 3)[-1]
    x, y = obs.pose("sphere").xy
    assert x > 0.02 and y < -0.02
    assert abs(x + y) < 1e-9


def test_sliding_from_rest_follows_constant_acceleration() -> None:
    # no drag, no lag, a fine step: x(t) = 0.5 * g * slope * t^2
    config = MockConfig(timestep_s=0.001, actuator_time_constant_s=0.0, drag_per_s=0.0)
    platform = MockPlatform(LAYOUT, config)
    platform.reset(one_object(-0.4, 0.0))
    slope = 0.1 / LAYOUT.pitch_m
    run(platform, x_ramp(LAYOUT, 0.1), 4)
    travelled = platform.true_positions()["sphere"][0] + 0.4
    assert travelled == pytest.approx(0.5 * 9.81 * slope * 0.4**2, rel=0.01)


def test_drag_gives_a_terminal_speed() -> None:
    drag = 5.0
    config = MockConfig(timestep_s=0.001, actuator_time_constant_s=0.0, drag_per_s=drag)
    layout = Layout(1, 16, pitch_m=0.5)
    platform = MockPlatform(layout, config)
    platform.reset(one_object(-3.9, 0.0))
    ramp = x_ramp(layout, 0.02)  # slope 0.04
    run(platform, ramp, 10)
    x0 = platform.true_positions()["sphere"][0]
    run(platform, ramp, 10)
    speed = (platform.true_positions()["sphere"][0] - x0) / 1.0
    assert speed == pytest.approx(9.81 * 0.04 / drag, rel=0.01)


# ---------------------------------------------------------------------------- clamping


def test_commands_are_clamped_to_the_stroke() -> None:
    limits = ActuatorLimits(lower_m=-0.1, upper_m=0.15)
    platform = MockPlatform(LAYOUT, limits=limits)
    platform.reset(one_object(0.0, 0.0))
    commands = commands_from_mapping(platform, {0: 0.5, 8: -0.3, 4: 0.1})
    obs = platform.apply(commands)
    expected = commands_from_mapping(platform, {0: 0.15, 8: -0.1, 4: 0.1})
    assert obs.applied_commands == pytest.approx(expected)
    (event,) = [e for e in obs.events if e.kind == "command_clamped"]
    assert event.data["actuators"] == [0, 8]
    assert event.time_s == obs.time_s
    for obs in run(platform, commands, 10):
        assert np.all(obs.actuator_heights <= 0.15 + 1e-12)
        assert np.all(obs.actuator_heights >= -0.1 - 1e-12)
    assert obs.actuator_heights == pytest.approx(expected, abs=1e-6)
    assert platform.apply(expected).events == ()


# ---------------------------------------------------------------------------- leaving


def _events(observations: Sequence[Observation], name: str) -> list[str]:
    return [
        e.kind
        for o in observations
        for e in o.events
        if e.kind.startswith("object_") and e.data.get("object") == name
    ]


def test_leaving_the_platform_emits_each_event_once() -> None:
    platform = MockPlatform(LAYOUT)
    scene = Scene(
        (
            PlacedObject(get_object("sphere"), 0.3, 0.0),
            PlacedObject(get_object("cube"), -0.3, 0.3),  # on a level module: stays
        )
    )
    # lower the right column: M1 and M3 slope towards +x, M0 and M2 stay level
    commands = commands_from_mapping(platform, {2: -0.1, 5: -0.1, 8: -0.1})
    for _ in range(2):  # reset clears the record
        platform.reset(scene)
        observations = run(platform, commands, 15)
        assert _events(observations, "sphere") == [
            "object_outside_workspace",
            "object_off_platform",
        ]
        assert _events(observations, "cube") == []
        off = next(
            (i, e)
            for i, o in enumerate(observations)
            for e in o.events
            if e.kind == "object_off_platform"
        )
        index, event = off
        assert event.data["position"][0] > 0.5 + 0.1
        outside = next(
            e for o in observations for e in o.events if e.kind == "object_outside_workspace"
        )
        assert 0.5 < outside.data["position"][0] <= 0.6 + 0.05
        assert outside.time_s <= event.time_s
        # after falling off: no more xy motion, z drops to the floor
        later = [o.pose("sphere") for o in observations[index + 1 :]]
        assert len(later) >= 3
        assert all(p.xy == pytest.approx(later[0].xy, abs=1e-12) for p in later)
        assert later[-1].position[2] < REST - 0.3
        assert platform.true_positions()["sphere"][2] == pytest.approx(
            get_object("sphere").half_height_m
        )
        assert platform.true_positions()["cube"][:2] == pytest.approx([-0.3, 0.3])


def test_an_object_stopping_on_the_margin_is_only_outside() -> None:
    platform = MockPlatform(LAYOUT, MockConfig(drag_per_s=20.0))
    platform.reset(one_object(0.35, 0.0))
    observations = run(platform, x_ramp(LAYOUT, 0.1), 20)
    observations += run(platform, platform.level(), 10)
    assert _events(observations, "sphere") == ["object_outside_workspace"]
    x = platform.true_positions()["sphere"][0]
    assert 0.5 < x < 0.6


# ---------------------------------------------------------------------------- tracking


def test_tracker_frames_come_at_the_tracker_rate() -> None:
    rate = 35.0
    platform = MockPlatform(LAYOUT, MockConfig(tracker=TrackerConfig(rate_hz=rate)))
    platform.reset(one_object(0.0, 0.0))
    for obs in run(platform, x_ramp(LAYOUT, 0.05), 6):
        pose = obs.pose("sphere")
        assert pose.valid
        frame = pose.timestamp_s * rate
        assert frame == pytest.approx(round(frame), abs=1e-6)
        assert obs.time_s - 1 / rate - 1e-9 < pose.timestamp_s <= obs.time_s + 1e-9


def test_dropouts_keep_the_stale_pose() -> None:
    config = MockConfig(tracker=TrackerConfig(dropout_probability=1.0))
    platform = MockPlatform(LAYOUT, config)
    first = platform.reset(one_object(-0.25, 0.0)).pose("sphere")
    assert first.timestamp_s == 0.0
    for obs in run(platform, x_ramp(LAYOUT, 0.1), 3):
        pose = obs.pose("sphere")
        assert not pose.valid
        assert pose.timestamp_s == 0.0
        assert np.array_equal(pose.position, first.position)
    assert platform.true_positions()["sphere"][0] > -0.2  # the object did move


def test_partial_dropouts() -> None:
    config = MockConfig(tracker=TrackerConfig(dropout_probability=0.5))
    platform = MockPlatform(LAYOUT, config)
    platform.reset(one_object(0.0, 0.0))
    observations = run(platform, platform.level(), 60)
    valid = [o.pose("sphere").valid for o in observations]
    assert 10 < sum(valid) < 50
    for obs in observations:
        pose = obs.pose("sphere")
        if pose.valid:
            assert pose.timestamp_s == pytest.approx(obs.time_s, abs=1e-9)
        else:
            assert pose.timestamp_s < obs.time_s - 1e-9


def test_tracker_noise_statistics() -> None:
    std = 0.002
    config = MockConfig(tracker=TrackerConfig(noise_std_m=std))
    platform = MockPlatform(LAYOUT, config)
    platform.reset(one_object(0.1, -0.1, seed=11))
    truth = platform.true_positions()["sphere"]
    errors = np.array(
        [o.pose("sphere").position - truth for o in run(platform, platform.level(), 400)]
    )
    assert np.all(platform.true_positions()["sphere"] == truth)
    assert errors.shape == (400, 3)
    for axis in range(3):
        assert np.std(errors[:, axis]) == pytest.approx(std, rel=0.2)
        assert abs(np.mean(errors[:, axis])) < 4 * std / math.sqrt(400)


# ---------------------------------------------------------------------------- determinism


def _trace(seed: int) -> list[Observation]:
    config = MockConfig(tracker=TrackerConfig(noise_std_m=0.001, dropout_probability=0.2))
    platform = MockPlatform(LAYOUT, config)
    scene = Scene(
        (
            PlacedObject(get_object("sphere"), 0.3, 0.0),
            PlacedObject(with_name(get_object("sphere"), "sphere-2"), -0.2, 0.2),
        ),
        seed=seed,
    )
    observations = [platform.reset(scene)]
    rng = np.random.default_rng(3)  # the same commands for every trace
    for _ in range(12):
        observations.append(platform.apply(rng.uniform(-0.25, 0.25, LAYOUT.n_actuators)))
    return observations


def _flatten(observations: Sequence[Observation]) -> list[object]:
    flat: list[object] = []
    for o in observations:
        flat.append(o.time_s)
        flat.extend(o.actuator_heights.tolist() + o.applied_commands.tolist())
        for pose in o.objects.values():
            flat.extend([*pose.position.tolist(), pose.valid, pose.timestamp_s])
        flat.extend((e.kind, e.time_s, e.message) for e in o.events)
    return flat


def test_same_scene_and_seed_give_identical_observations() -> None:
    assert _flatten(_trace(5)) == _flatten(_trace(5))


def test_another_seed_gives_other_tracker_noise() -> None:
    assert _flatten(_trace(5)) != _flatten(_trace(6))

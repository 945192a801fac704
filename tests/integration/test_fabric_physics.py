"""First-principles behaviour of the MuJoCo fabric platform on the taut sheet (``--fabric
taut``; the draped default's: test_draped_sheet.py and test_draped_tuning.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mantagrid.control.passing import passing_commands, timed_schedule_for
from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE, get_object
from mantagrid.platform.base import Observation, PlacedObject, Scene
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig

pytestmark = pytest.mark.sim

TAUT = FabricPlatformConfig.taut()

BAD_EVENTS = {"object_below_fabric", "object_off_platform"}


def _kinds(observations: list[Observation]) -> set[str]:
    return {event.kind for obs in observations for event in obs.events}


@pytest.fixture(scope="module")
def platform_2x2() -> FabricPlatform:
    return FabricPlatform(Layout(2, 2), TAUT)


@pytest.mark.parametrize("name", list(CATALOGUE))
def test_object_on_level_platform_settles_and_stays(
    platform_2x2: FabricPlatform, name: str
) -> None:
    layout = platform_2x2.layout
    spec = get_object(name)
    platform_2x2.reset(Scene((PlacedObject(spec, *layout.module_center(0)),)))
    observations = [platform_2x2.apply(platform_2x2.level()) for _ in range(10)]
    settled = platform_2x2.true_positions()[name].copy()
    max_drift = 0.0
    for _ in range(50):  # 5 s on a level surface
        observations.append(platform_2x2.apply(platform_2x2.level()))
        drift = float(np.linalg.norm(platform_2x2.true_positions()[name][:2] - settled[:2]))
        max_drift = max(max_drift, drift)
    assert max_drift < 0.03, f"{name} drifted {max_drift:.3f} m on a level surface"
    assert not (_kinds(observations) & BAD_EVENTS)
    # it rests on the fabric: its centre is above the sheet's mid-surface by about its
    # half height plus the sheet's contact radius
    final = platform_2x2.true_positions()[name]
    gap = final[2] - platform_2x2.surface_height(final[0], final[1])
    radius = platform_2x2.config.fabric.radius_m
    assert 0.5 * spec.half_height_m < gap < spec.half_height_m + radius + 0.02


@pytest.mark.parametrize("uphill_deg", [0.0, 30.0, 60.0, 135.0])
def test_tilted_module_sends_sphere_downhill(uphill_deg: float) -> None:
    layout = Layout(1, 1)
    platform = FabricPlatform(layout, TAUT)
    sphere = get_object("sphere")
    platform.reset(Scene((PlacedObject(sphere, 0.0, 0.0),)))
    # a plane tilted by atan(0.3) = 16.7 deg, rising towards uphill_deg: z = s * (u . xy).
    # (Small tilts only shift the sphere inside the sag of the sheet: the bowl that the
    # fabric forms between its four actuators holds it.)
    uphill = np.array([math.cos(math.radians(uphill_deg)), math.sin(math.radians(uphill_deg))])
    commands = np.array([0.3 * float(uphill @ xy) for xy in layout.actuator_positions])
    start = platform.true_positions()["sphere"][:2].copy()
    observations = [platform.apply(commands) for _ in range(5)]
    moved = platform.true_positions()["sphere"][:2] - start
    assert np.linalg.norm(moved) > 0.03, "the sphere did not roll on a tilted module"
    cos_angle = float(moved @ -uphill) / float(np.linalg.norm(moved))
    angle = math.degrees(math.acos(max(-1.0, min(1.0, cos_angle))))
    assert angle < 20.0, f"rolled {angle:.1f} deg away from steepest descent"
    assert not (_kinds(observations) & BAD_EVENTS)


@pytest.mark.parametrize("name", ["sphere", "puck"])
@pytest.mark.parametrize("dst", [1, 2])
def test_passing_pattern_moves_object_into_neighbour_and_it_stops(
    platform_2x2: FabricPlatform, name: str, dst: int
) -> None:
    layout = platform_2x2.layout
    spec = get_object(name)
    schedule = timed_schedule_for(name)
    platform_2x2.reset(Scene((PlacedObject(spec, *layout.module_center(0)),)))
    tilt = passing_commands(layout, 0, dst, schedule.h_raise_m)
    observations = [platform_2x2.apply(tilt) for _ in range(round(schedule.t_raise_s / 0.1))]
    observations += [
        platform_2x2.apply(platform_2x2.level()) for _ in range(round(schedule.t_settle_s / 0.1))
    ]
    before = platform_2x2.true_positions()[name].copy()
    observations.append(platform_2x2.apply(platform_2x2.level()))
    after = platform_2x2.true_positions()[name]
    assert layout.module_at(after[0], after[1]) == dst, f"{name} ended at {after[:2]}"
    speed = float(np.linalg.norm(after[:2] - before[:2])) / 0.1
    assert speed < 0.02, f"{name} still moving at {speed:.3f} m/s"
    assert not (_kinds(observations) & BAD_EVENTS)
    tracked = observations[-1].objects[name]
    assert tracked.valid and np.allclose(tracked.position, after, atol=0.01)


def test_steep_tilt_sends_sphere_off_and_is_reported() -> None:
    layout = Layout(1, 1)
    platform = FabricPlatform(layout, TAUT)
    platform.reset(Scene((PlacedObject(get_object("sphere"), 0.0, 0.0),)))
    commands = np.array([0.2 if x < 0 else -0.2 for x, _ in layout.actuator_positions])
    observations = [platform.apply(commands) for _ in range(30)]
    kinds = [event.kind for obs in observations for event in obs.events]
    assert kinds.count("object_outside_workspace") == 1
    assert kinds.count("object_off_platform") == 1
    assert platform.true_positions()["sphere"][0] > layout.width_m / 2


def test_same_seed_same_trajectory_and_seed_changes_only_tracking() -> None:
    from mantagrid.platform.tracking import TrackerConfig

    tracker = TrackerConfig(noise_std_m=0.002, dropout_probability=0.1)
    config = TAUT.model_copy(update={"tracker": tracker})
    layout = Layout(1, 1)
    sphere = get_object("sphere")
    commands = [np.array([0.03, 0.03, -0.03, -0.03])] * 3 + [np.zeros(4)] * 2

    def run(seed: int) -> tuple[list[Observation], np.ndarray]:
        with FabricPlatform(layout, config) as platform:
            obs = [platform.reset(Scene((PlacedObject(sphere, 0.05, -0.02),), seed=seed))]
            obs += [platform.apply(c) for c in commands]
            return obs, platform.true_positions()["sphere"]

    a, truth_a = run(7)
    b, truth_b = run(7)
    c, truth_c = run(8)
    for oa, ob in zip(a, b, strict=True):
        assert oa.time_s == ob.time_s
        np.testing.assert_array_equal(oa.actuator_heights, ob.actuator_heights)
        np.testing.assert_array_equal(oa.objects["sphere"].position, ob.objects["sphere"].position)
        assert oa.objects["sphere"].valid == ob.objects["sphere"].valid
    np.testing.assert_array_equal(truth_a, truth_b)
    np.testing.assert_array_equal(truth_a, truth_c)  # the tracker never touches physics
    assert any(
        not np.array_equal(oa.objects["sphere"].position, oc.objects["sphere"].position)
        for oa, oc in zip(a, c, strict=True)
    )

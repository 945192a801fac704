"""The actuators' speed limit on both simulated backends: the measured heights move no
faster than the limit, both tile modes of the surface agree, and a module that levels at
the firmware's speed no longer throws a resting sphere up (at ``v`` the surface under it
rises at about ``v``, a ballistic hop of ``v^2 / 2g`` = 1 mm at 0.15 m/s; the lag alone
starts the same levelling at several m/s)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Platform, Scene
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig
from mantagrid.platform.fabric.config import ActuatorConfig
from mantagrid.platform.surface import SurfaceConfig, SurfacePlatform

pytestmark = pytest.mark.sim

FIRMWARE_SPEED_M_S = 0.15
"""``max_speed_um_s`` of firmware/src/axis.h."""
LAYOUT = Layout(2, 2)
PASS = np.zeros(LAYOUT.n_actuators)
PASS[[0, 3]] = 0.16  # M0 raised on its far side, the rest of the grid lowered: M0 -> M1
PASS[[1, 4, 2, 5]] = -0.16


def _speeds(platform: Platform, commands: list[np.ndarray]) -> np.ndarray:
    """The largest speed (m/s) of any actuator over each control period."""
    before = platform.actuator_heights()
    out = []
    for command in commands:
        platform.apply(command)
        now = platform.actuator_heights()
        out.append(np.abs(now - before).max() / platform.control_period_s)
        before = now
    return np.array(out)


@pytest.mark.parametrize("update", ["period", "step"])
def test_the_surface_actuators_move_no_faster_than_the_limit(update: str) -> None:
    limited = SurfacePlatform(
        LAYOUT, SurfaceConfig(tile_update=update, actuator_max_speed_m_s=FIRMWARE_SPEED_M_S)
    )
    limited.reset(Scene(()))
    speeds = _speeds(limited, [PASS] * 20 + [np.zeros(LAYOUT.n_actuators)] * 20)
    assert speeds.max() <= FIRMWARE_SPEED_M_S * (1 + 1e-9)
    assert speeds.max() > 0.9 * FIRMWARE_SPEED_M_S  # it does move at the limit
    np.testing.assert_allclose(limited.actuator_heights(), 0.0, atol=1e-4)
    unlimited = SurfacePlatform(
        LAYOUT, SurfaceConfig(tile_update=update, actuator_max_speed_m_s=None)
    )
    unlimited.reset(Scene(()))
    assert _speeds(unlimited, [PASS] * 3)[0] > 1.0  # the lag alone: 0.16 m in a period


def test_both_tile_modes_follow_the_same_limited_heights() -> None:
    heights = []
    for update in ("period", "step"):
        config = SurfaceConfig(tile_update=update, actuator_max_speed_m_s=0.2)
        platform = SurfacePlatform(LAYOUT, config)
        platform.reset(Scene(()))
        for k in range(12):
            platform.apply(PASS * (1 if k < 6 else -0.5))
        heights.append(platform.actuator_heights())
    np.testing.assert_allclose(heights[0], heights[1], atol=1e-12)


def _highest_hop(config: SurfaceConfig) -> float:
    """How far above its resting gap a sphere rises while the grid levels after a pass
    that left it in M1's well."""
    platform = SurfacePlatform(LAYOUT, config)
    platform.reset(Scene((PlacedObject(get_object("sphere"), -0.05, 0.25),)))
    for _ in range(30):
        platform.apply(PASS)

    def gap() -> float:
        pos = platform.true_positions()["sphere"]
        return float(pos[2] - platform.surface_height(pos[0], pos[1]))

    rest = gap()
    hops = []
    for _ in range(30):
        platform.apply(np.zeros(LAYOUT.n_actuators))
        hops.append(gap() - rest)
    return max(hops)


@pytest.mark.parametrize("update", ["period", "step"])
def test_levelling_at_the_firmwares_speed_does_not_throw_a_resting_sphere(update: str) -> None:
    unlimited = SurfaceConfig(tile_update=update, actuator_max_speed_m_s=None)
    assert _highest_hop(unlimited) > 0.05
    limited = SurfaceConfig(tile_update=update, actuator_max_speed_m_s=FIRMWARE_SPEED_M_S)
    assert _highest_hop(limited) < 0.003
    assert SurfaceConfig(tile_update=update) == limited  # the default since 0.7


def test_the_fabric_actuators_move_no_faster_than_the_limit() -> None:
    layout = Layout(1, 1)
    taut = FabricPlatformConfig.taut()
    config = taut.model_copy(update={"actuator": ActuatorConfig(max_speed_m_s=FIRMWARE_SPEED_M_S)})
    platform = FabricPlatform(layout, config)
    platform.reset(Scene(()))
    command = np.array([0.1, -0.1, -0.1, 0.1])
    speeds = _speeds(platform, [command] * 12)
    # the servo behind the filter adds a few per cent of overshoot at most
    assert speeds.max() <= 1.05 * FIRMWARE_SPEED_M_S
    assert speeds[1:5].min() > 0.9 * FIRMWARE_SPEED_M_S  # after the lag's first period
    np.testing.assert_allclose(platform.actuator_heights(), command, atol=0.01)
    unlimited = FabricPlatform(layout, taut)
    unlimited.reset(Scene(()))
    assert _speeds(unlimited, [command])[0] > 0.6  # 0.1 m within a period

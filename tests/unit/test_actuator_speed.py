"""The simulated actuators' speed limit (pure numpy): the reference slews at most
``v * dt`` per step and arrives; a lag that follows it moves no faster than ``v``."""

from __future__ import annotations

import numpy as np
import pytest

from mantagrid.errors import ConfigError
from mantagrid.platform.actuator_speed import SpeedLimitedReference, lag_path
from mantagrid.platform.fabric.config import ActuatorConfig, FabricPlatformConfig
from mantagrid.platform.surface.config import SurfaceConfig

DT = 0.001


def test_the_reference_slews_at_the_limit_and_arrives() -> None:
    ramp = SpeedLimitedReference(3, 0.15, DT)
    command = np.array([0.1, -0.03, 0.0])
    path = np.array([ramp.advance(command).copy() for _ in range(1000)])
    steps = np.abs(np.diff(np.vstack([np.zeros(3), path]), axis=0))
    assert steps.max() <= 0.15 * DT + 1e-15
    # 0.1 m at 0.15 m/s takes 0.667 s: after 0.5 s it is at 0.075 m, then it arrives
    assert path[499, 0] == pytest.approx(0.075, abs=1e-12)
    np.testing.assert_allclose(path[-1], command, atol=1e-15)
    assert path[-1, 2] == 0.0  # an actuator commanded where it is stays put


def test_the_path_of_a_held_command_is_the_steps_one_by_one() -> None:
    command = np.array([0.2, -0.2, 0.01])
    one = SpeedLimitedReference(3, 0.3, DT)
    many = SpeedLimitedReference(3, 0.3, DT)
    one.reset(np.array([0.0, 0.05, 0.0]))
    many.reset(np.array([0.0, 0.05, 0.0]))
    stepped = np.array([one.advance(command).copy() for _ in range(40)])
    np.testing.assert_allclose(many.path(command, 40), stepped, atol=1e-15)
    np.testing.assert_allclose(many.reference, one.reference, atol=1e-15)


def test_a_lag_of_a_speed_limited_reference_is_no_faster_than_the_limit() -> None:
    tau, v = 0.05, 0.15
    alpha = 1.0 - np.exp(-DT / tau)
    ramp = SpeedLimitedReference(1, v, DT)
    command = np.array([0.16])
    references = np.vstack([ramp.path(command, 2000), ramp.path(-command, 3000)])
    heights = lag_path(np.zeros(1), references, alpha)
    speed = np.abs(np.diff(np.vstack([np.zeros(1), heights]), axis=0)) / DT
    assert speed.max() <= v * (1 + 1e-9)
    assert heights[1999, 0] == pytest.approx(0.16, abs=1e-3)
    # the lag alone starts a 0.16 m step at 0.16 / tau = 3.2 m/s
    alone = lag_path(np.zeros(1), np.full((10, 1), 0.16), alpha)
    assert alone[0, 0] / DT > 3.0


@pytest.mark.parametrize("bad", [0.0, -0.1, float("inf"), float("nan")])
def test_a_bad_limit_is_refused(bad: float) -> None:
    with pytest.raises(ConfigError):
        SpeedLimitedReference(2, bad, DT)


def test_no_limit_leaves_the_configs_dumps_as_they_were() -> None:
    # the dumps key and define stored experiment rows: a config that does not set the
    # limit must dump exactly as before the limit existed (the fabric's default; the
    # surface's default is the firmware's limit since 0.7)
    assert "max_speed_m_s" not in FabricPlatformConfig().to_dict()["actuator"]
    unlimited = SurfaceConfig(actuator_max_speed_m_s=None)
    assert "actuator_max_speed_m_s" not in unlimited.to_dict()
    assert "actuator_max_speed_m_s" not in unlimited.model_dump_json()
    assert SurfaceConfig().actuator_max_speed_m_s == 0.15
    limited = FabricPlatformConfig(actuator=ActuatorConfig(max_speed_m_s=0.15))
    assert limited.to_dict()["actuator"]["max_speed_m_s"] == 0.15
    assert FabricPlatformConfig(**limited.to_dict()) == limited
    assert SurfaceConfig(actuator_max_speed_m_s=0.15).to_dict()["actuator_max_speed_m_s"] == 0.15

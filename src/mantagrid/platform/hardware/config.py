"""The platform YAML: boards, motion capture and platform settings in one file.

The file has three parts (full example: ``examples/hardware/platform-2x2.yaml``, reference:
``docs/hardware/platform.md``)::

    boards: [...]            # the actuator boards (HardwareConfig, docs/hardware/actuators.md)
    timeouts: {...}          # \\ also HardwareConfig
    watchdog_s: 0.5          # |
    poll_rate_hz: 20         # /
    mocap:                   # MocapConfig (docs/hardware/mocap.md)
      server_address: 127.0.0.1
      objects: {sphere: 1}   # scene object name -> rigid body id or Motive name
    platform:                # PlatformSettings (below)
      grid: 2x2
      control_period_s: 0.1

:func:`load_platform_config` reads and validates all of it; every error is a
:class:`~mantagrid.errors.HardwareConfigError` whose message names the bad key
(``platform.level_tolerance_m: ...``, ``mocap.objects: ...``, ``boards[3].port: ...``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError

from mantagrid.configuration import ConfigModel, Number, describe_validation_error
from mantagrid.drivers.config import (
    HardwareConfig,
    parse_hardware_config,
    read_config_yaml,
)
from mantagrid.errors import ConfigError, HardwareConfigError
from mantagrid.layout import DEFAULT_PITCH_M, Layout
from mantagrid.mocap.tracker import MocapConfig
from mantagrid.platform.base import DEFAULT_CONTROL_PERIOD_S, DEFAULT_REST_HEIGHT_M, ActuatorLimits

HomingMethod = Literal["stall", "zero", "none"]


class PlatformSettings(ConfigModel):
    """The ``platform:`` section: geometry, pacing, homing, reset checks."""

    grid: str = Field("2x2", description="modules as ROWSxCOLS")
    pitch_m: Number = Field(DEFAULT_PITCH_M, description="actuator spacing (m)")
    rest_height_m: Number = Field(
        DEFAULT_REST_HEIGHT_M, gt=0.0, le=5.0, description="surface height at rest (m)"
    )
    control_period_s: Number = Field(
        DEFAULT_CONTROL_PERIOD_S, ge=0.02, le=1.0, description="one apply() (s)"
    )
    pace: bool = Field(
        True,
        description="hold every apply() to control_period_s of wall-clock time; false only "
        "for tests and benchmarks (apply returns as soon as the boards answered)",
    )
    overrun_tolerance_s: Number = Field(
        0.01, ge=0.0, le=1.0, description="lateness above which a period counts as overrun"
    )
    homing: HomingMethod = Field(
        "stall",
        description="position reference at connect: stall (sensorless, drive to the bottom "
        "stop), zero (declare the carriages at zero_position_m), none (already homed)",
    )
    zero_position_m: Number = Field(
        0.2, ge=0.0, le=0.4, description="homing: zero - hardware position of every carriage"
    )
    homing_timeout_s: Number = Field(30.0, gt=0.0, le=600.0)
    level_tolerance_m: Number = Field(
        0.002, gt=0.0, le=0.05, description="reset: every actuator within this of rest"
    )
    level_timeout_s: Number = Field(10.0, gt=0.0, le=120.0, description="reset: wait to level")
    tracking_timeout_s: Number = Field(
        1.0, gt=0.0, le=60.0, description="reset: wait for every scene object to be tracked"
    )
    start_tolerance_m: Number = Field(
        0.05,
        gt=0.0,
        le=1.0,
        description="reset: a tracked start further than this from the scene's start is "
        "reported (start_mismatch event)",
    )
    on_stall: Literal["stop", "degrade"] = Field(
        "stop",
        description="a stalled actuator: stop everything and raise (stop), or mark it dead "
        "where it stalled and go on without it (degrade: an actuator_dead event; the "
        "controllers route round it)",
    )

    def layout(self) -> Layout:
        """The grid this file describes (:class:`HardwareConfigError` if malformed)."""
        try:
            return Layout.from_grid(self.grid, pitch_m=self.pitch_m)
        except ConfigError as exc:
            raise HardwareConfigError(f"platform.grid/pitch_m: {exc}") from None


class HardwarePlatformConfig(ConfigModel):
    """The whole platform YAML, validated."""

    hardware: HardwareConfig
    """The boards part (``boards``, ``timeouts``, ``watchdog_s``, ``poll_rate_hz``)."""
    mocap: MocapConfig
    platform: PlatformSettings = PlatformSettings()
    source: str = "platform config"
    """Where it was read from (for messages)."""

    def layout(self) -> Layout:
        return self.platform.layout()

    def check_layout(self, layout: Layout) -> None:
        """Raise :class:`HardwareConfigError` unless ``layout`` is the grid of this file."""
        own = self.layout()
        if (own.rows, own.cols, own.pitch_m) != (layout.rows, layout.cols, layout.pitch_m):
            raise HardwareConfigError(
                f"{self.source}: describes a {own.grid} platform with pitch {own.pitch_m:g} m "
                f"(platform.grid, platform.pitch_m), not {layout.grid} with pitch "
                f"{layout.pitch_m:g} m"
            )
        self.hardware.check_layout(layout)

    def actuator_limits(self) -> ActuatorLimits:
        """The stroke every actuator can do: the intersection of the axes' soft limits."""
        axes = [axis for board in self.hardware.boards for axis in board.axes.values()]
        lower = max(axis.height_limits_m[0] for axis in axes)
        upper = min(axis.height_limits_m[1] for axis in axes)
        if not lower < 0.0 < upper:
            raise HardwareConfigError(
                f"{self.source}: the axes' soft limits (as heights, offset_m applied) have the "
                f"common range [{lower:g}, {upper:g}] m, which must contain the rest height 0"
            )
        return ActuatorLimits(
            lower_m=lower, upper_m=upper, rest_height_m=self.platform.rest_height_m
        )


def _section(data: Mapping[str, Any], key: str, source: str) -> Mapping[str, Any]:
    value = data.get(key)
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise HardwareConfigError(f"{source}: {key}: must be a mapping, got {type(value).__name__}")
    return value


def parse_platform_config(data: Any, source: str = "platform config") -> HardwarePlatformConfig:
    """Validate an already loaded mapping (for instance from YAML)."""
    if not isinstance(data, Mapping):
        raise HardwareConfigError(
            f"{source}: the top level must be a mapping with 'boards', 'mocap' and "
            f"'platform' keys, got {type(data).__name__}"
        )
    if data.get("mocap") is None:
        raise HardwareConfigError(
            f"{source}: mocap: missing section (server address, ports and the rigid body of "
            "every object; see docs/hardware/mocap.md)"
        )
    boards_part = {k: v for k, v in data.items() if k != "platform"}
    hardware = parse_hardware_config(boards_part, source=source)
    mocap_part = _section(data, "mocap", source)
    try:
        mocap = MocapConfig.model_validate(dict(mocap_part))
    except ValidationError as exc:
        raise HardwareConfigError(describe_validation_error(exc, source, prefix="mocap")) from None
    try:
        settings = PlatformSettings.model_validate(dict(_section(data, "platform", source)))
    except ValidationError as exc:
        raise HardwareConfigError(
            describe_validation_error(exc, source, prefix="platform")
        ) from None
    config = HardwarePlatformConfig(
        hardware=hardware, mocap=mocap, platform=settings, source=source
    )
    layout = config.layout()
    try:
        hardware.check_layout(layout)
    except HardwareConfigError as exc:
        raise HardwareConfigError(f"{source}: {exc}") from None
    config.actuator_limits()
    return config


def load_platform_config(path: str | Path) -> HardwarePlatformConfig:
    """Read and validate a platform YAML; :class:`HardwareConfigError` names the bad key."""
    data = read_config_yaml(path, "platform config")
    return parse_platform_config(data, source=str(path))

"""The hardware YAML: actuator boards, their axes and calibration, link timeouts.

Example (see ``examples/hardware/platform-2x2.yaml`` and ``docs/hardware/actuators.md``)::

    boards:
      - id: A0
        port: /dev/ttyACM0          # or any pyserial URL, e.g. socket://127.0.0.1:7000
        axes:
          0: {actuator: 0}          # defaults: metres_per_rev 0.04, direction 1,
                                    # offset_m -0.2, soft_limits_m [0.005, 0.395]
    timeouts: {ready_s: 3.0, reply_s: 0.25, retries: 2}
    watchdog_s: 0.5
    poll_rate_hz: 20

Frames: the firmware reports the carriage position ``p`` in metres above the bottom end
stop (0 to 0.4 m; ``metres_per_rev`` and ``direction`` are its calibration, sent to the
board at connect). The platform height relative to rest is ``h = p + offset_m``, so the
default offset of -0.2 m maps the 0.4 m stroke onto the platform's +-0.2 m. Soft limits
are in the hardware frame ``p``.

Other top-level keys are refused (a typo must not pass silently), except ``mocap`` and
``platform``, which belong to the motion-capture and platform configurations and are
validated elsewhere.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from mantagrid.configuration import (
    ConfigModel,
    Integer,
    Number,
    describe_validation_error,
    read_yaml,
)
from mantagrid.errors import HardwareConfigError
from mantagrid.layout import Layout

HARDWARE_STROKE_M = 0.4
"""Travel of one actuator between its end stops (metres, hardware frame)."""

MAX_AXES_PER_BOARD = 3
"""The CNC shield drives up to three axes (X, Y, Z) per board."""

DEFAULT_BAUD = 115200


class AxisConfig(ConfigModel):
    """One axis of a board: which actuator it drives and how it is calibrated."""

    actuator: Integer = Field(ge=0, description="Actuator id (row-major, see mantagrid.layout)")
    metres_per_rev: Number = Field(
        0.04, ge=0.001, le=2.0, description="Carriage travel per motor revolution (m)"
    )
    direction: Literal[1, -1] = Field(
        1, description="+1 if the AS5600 angle grows when the carriage goes up, else -1"
    )
    offset_m: Number = Field(
        -HARDWARE_STROKE_M / 2,
        ge=-1.0,
        le=1.0,
        description="Platform height = hardware position + offset_m",
    )
    soft_limits_m: tuple[Number, Number] = Field(
        (0.005, 0.395), description="[lower, upper] hardware position the board may go to (m)"
    )

    @field_validator("direction", mode="before")
    @classmethod
    def _no_boolean_direction(cls, value: Any) -> Any:
        if isinstance(value, bool):
            raise ValueError("must be 1 or -1, not a boolean")
        return value

    @field_validator("soft_limits_m")
    @classmethod
    def _limits_ordered(cls, value: tuple[Number, Number]) -> tuple[Number, Number]:
        lower, upper = value
        if not lower < upper:
            raise ValueError(f"lower limit {lower:g} m must be below upper limit {upper:g} m")
        if lower < 0.0 or upper > HARDWARE_STROKE_M:
            raise ValueError(
                f"limits [{lower:g}, {upper:g}] m must lie within the stroke "
                f"[0, {HARDWARE_STROKE_M:g}] m"
            )
        return value

    def height_of(self, position_m: float) -> float:
        """Platform height (relative to rest) of a hardware position."""
        return position_m + self.offset_m

    def position_of(self, height_m: float) -> float:
        """Hardware position of a platform height."""
        return height_m - self.offset_m

    @property
    def height_limits_m(self) -> tuple[float, float]:
        """The soft limits as platform heights."""
        return (self.height_of(self.soft_limits_m[0]), self.height_of(self.soft_limits_m[1]))


class BoardConfig(ConfigModel):
    """One Arduino board: where it is plugged in and what its axes drive."""

    id: str = Field(pattern=r"^[A-Za-z0-9_-]{1,8}$", description="Board id stored on the board")
    port: str = Field(min_length=1, description="Device path or pyserial URL")
    baud: Integer = Field(DEFAULT_BAUD, gt=0, le=4_000_000)
    resets_on_open: bool = Field(
        True,
        description="The board resets when the port opens (an Uno does): wait for READY",
    )
    axes: dict[int, AxisConfig] = Field(min_length=1)

    @field_validator("axes", mode="before")
    @classmethod
    def _no_boolean_axis(cls, value: Any) -> Any:
        if isinstance(value, Mapping) and any(isinstance(k, bool) for k in value):
            raise ValueError("axis indices must be integers 0, 1, 2 (not true or false)")
        return value

    @field_validator("axes")
    @classmethod
    def _axes_contiguous(cls, value: dict[int, AxisConfig]) -> dict[int, AxisConfig]:
        indices = sorted(value)
        if indices != list(range(len(indices))) or len(indices) > MAX_AXES_PER_BOARD:
            raise ValueError(
                f"axis indices must be 0..n-1 with at most {MAX_AXES_PER_BOARD} axes, got {indices}"
            )
        return value


class TimeoutConfig(ConfigModel):
    """How long the driver waits on a board, and how often it tries again."""

    ready_s: Number = Field(3.0, gt=0.0, le=60.0, description="Wait for READY after opening")
    reply_s: Number = Field(0.25, gt=0.0, le=10.0, description="Wait for one reply")
    retries: Integer = Field(2, ge=0, le=10, description="Extra attempts after a timeout")


class HardwareConfig(ConfigModel):
    """The whole hardware YAML (the actuator part)."""

    boards: list[BoardConfig] = Field(min_length=1)
    timeouts: TimeoutConfig = TimeoutConfig()
    watchdog_s: Number = Field(0.5, ge=0.05, le=60.0, description="Board command watchdog")
    poll_rate_hz: Number = Field(20.0, ge=0.5, le=1000.0, description="State polling rate")
    mocap: Any = Field(None, description="Motion-capture settings (validated elsewhere)")
    platform: Any = Field(None, description="Platform settings (validated elsewhere)")

    @model_validator(mode="after")
    def _consistent(self) -> HardwareConfig:
        ids: dict[str, int] = {}
        ports: dict[str, int] = {}
        actuators: dict[int, str] = {}
        for b, board in enumerate(self.boards):
            if board.id in ids:
                raise ValueError(
                    f"boards[{b}].id: board id {board.id!r} is also used by boards[{ids[board.id]}]"
                )
            ids[board.id] = b
            if board.port in ports:
                raise ValueError(
                    f"boards[{b}].port: port {board.port!r} is also used by "
                    f"boards[{ports[board.port]}]"
                )
            ports[board.port] = b
            for index, axis in sorted(board.axes.items()):
                here = f"boards[{b}].axes[{index}].actuator"
                if axis.actuator in actuators:
                    raise ValueError(
                        f"{here}: actuator {axis.actuator} is also driven by "
                        f"{actuators[axis.actuator]}"
                    )
                actuators[axis.actuator] = f"board {board.id} axis {index}"
        if self.watchdog_s < 2.0 / self.poll_rate_hz:
            raise ValueError(
                f"watchdog_s: {self.watchdog_s:g} s is shorter than two poll periods "
                f"(poll_rate_hz {self.poll_rate_hz:g}); the boards would stop between polls"
            )
        return self

    # ------------------------------------------------------------------ queries
    @property
    def actuator_ids(self) -> tuple[int, ...]:
        """Every configured actuator id, sorted."""
        return tuple(sorted(a.actuator for b in self.boards for a in b.axes.values()))

    def locate(self, actuator: int) -> tuple[BoardConfig, int]:
        """The board and axis index that drive ``actuator``."""
        for board in self.boards:
            for index, axis in board.axes.items():
                if axis.actuator == actuator:
                    return board, index
        raise HardwareConfigError(
            f"actuator {actuator} is not in the hardware configuration; configured: "
            f"{', '.join(map(str, self.actuator_ids))}"
        )

    def check_layout(self, layout: Layout) -> None:
        """Raise :class:`HardwareConfigError` unless the boards drive just the grid's actuators."""
        wanted = set(range(layout.n_actuators))
        have = set(self.actuator_ids)
        missing, extra = sorted(wanted - have), sorted(have - wanted)
        if missing or extra:
            parts = []
            if missing:
                parts.append(f"no board drives actuator(s) {', '.join(map(str, missing))}")
            if extra:
                parts.append(
                    f"actuator(s) {', '.join(map(str, extra))} do not exist on a {layout.grid} grid"
                )
            raise HardwareConfigError(
                f"boards: {'; '.join(parts)} (a {layout.grid} grid has actuators "
                f"0..{layout.n_actuators - 1})"
            )


def parse_hardware_config(data: Any, source: str = "hardware config") -> HardwareConfig:
    """Validate an already loaded mapping (for instance from YAML) as a hardware config."""
    if not isinstance(data, Mapping):
        raise HardwareConfigError(
            f"{source}: the top level must be a mapping with a 'boards' key, "
            f"got {type(data).__name__}"
        )
    try:
        return HardwareConfig.model_validate(dict(data))
    except ValidationError as exc:
        raise HardwareConfigError(
            describe_validation_error(exc, source, indexed=("axes",))
        ) from None


def read_config_yaml(path: str | Path, what: str) -> Any:
    """The decoded YAML of a config file; :class:`HardwareConfigError` if unreadable."""
    return read_yaml(path, what, HardwareConfigError)


def load_hardware_config(path: str | Path) -> HardwareConfig:
    """Read and validate a hardware YAML; :class:`HardwareConfigError` names the bad key."""
    data = read_config_yaml(path, "hardware config")
    return parse_hardware_config(data, source=str(path))

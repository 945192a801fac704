"""Settings of the surface backend (pure data, no MuJoCo import)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field

from mantagrid.configuration import ConfigModel
from mantagrid.platform.tracking import TrackerConfig


class SurfaceConfig(ConfigModel):
    """Everything the surface backend needs besides the layout, the scene and the surface
    parameters (those come from a calibration file, ``params_file``)."""

    omitted_when_none = frozenset({"actuator_max_speed_m_s"})

    params_file: Path | None = Field(
        None,
        description="surface parameters (YAML from `mantagrid surface calibrate`); "
        "None loads the calibrated 2x2 defaults shipped with the package",
    )
    timestep_s: float = Field(0.01, gt=0.0, le=0.01, description="physics step")
    control_period_s: float = Field(0.1, gt=0.0, le=10.0, description="one apply() (10 Hz)")
    rest_height_m: float = Field(0.7, gt=0.2, le=3.0)
    stroke_m: float = Field(0.2, gt=0.0, le=1.0, description="actuators move ±stroke")
    actuator_timeconst_s: float = Field(
        0.05, ge=0.0, le=2.0, description="first-order lag of the actuators (as the fabric's)"
    )
    actuator_max_speed_m_s: float | None = Field(
        0.15,
        gt=0.0,
        le=10.0,
        description="speed limit of the actuators (m/s; the firmware's, firmware/PROTOCOL.md): "
        "the lag follows a reference that slews at most this fast "
        "(mantagrid.platform.actuator_speed); None: the lag alone, unlimited (0.6 and "
        "before, and the fabric backend's default)",
    )
    sag_refresh_m: float = Field(
        0.002,
        ge=0.0,
        le=0.01,
        description="'step' tiles only: the sags (a slow function of the stretch: at most "
        "0.15 mm of sag per mm of actuator travel with the shipped parameters) are "
        "recomputed when an actuator "
        "moved this far since the last time; the corner heights are always exact",
    )
    tile_update: Literal["period", "step"] = Field(
        "period",
        description="'period': the tiles of a whole control period are planned at once, "
        "under the objects' extrapolated positions (fast; needs parabolic profiles, else "
        "'step' is used); 'step': placed under the objects' actual positions before every "
        "physics step (the reference)",
    )
    rise_lead_steps: float = Field(
        3.2,
        ge=0.0,
        le=20.0,
        description="'period' only: a tile over a rising surface is raised by the rise of "
        "this many physics steps, the lag of MuJoCo's soft contact behind a steadily rising "
        "tile (measured: 3.2 steps leaves an object within 0.3 mm of its resting gap at "
        "0.1 and 0.3 m/s; the contact's time constant is held at 2 steps by MuJoCo)",
    )
    carry_on_rising_surface: bool = Field(
        True,
        description="keep an object touching a rising surface on it (the contact tiles are "
        "mocap bodies, whose velocity MuJoCo does not see): with 'step' tiles its velocity "
        "is given at least the surface's normal velocity; with 'period' tiles the tile is "
        "raised by rise_lead_steps steps of the rise",
    )
    tracker: TrackerConfig = TrackerConfig()
    solver_iterations: int = Field(30, ge=1, le=1000)
    noslip_iterations: int = Field(
        1,
        ge=0,
        le=100,
        description="MuJoCo's no-slip solver passes: without them the soft friction lets a "
        "resting sphere creep (3.6 cm in 20 s on a level module; 0.04 mm with one pass)",
    )
    object_settle_s: float = Field(0.5, ge=0.0, le=20.0)
    drop_height_m: float = Field(0.003, ge=0.0, le=0.2)
    lost_below_rest_m: float = Field(0.45, gt=0.0)
    tile_margin_m: float = Field(
        0.05, gt=0.0, le=0.5, description="contact tile reaches this far beyond the footprint"
    )

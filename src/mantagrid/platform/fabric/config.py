"""Validated settings of the MuJoCo fabric simulation (pure data, no MuJoCo import)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, model_validator

from mantagrid.configuration import ConfigModel, read_yaml, validate
from mantagrid.errors import ConfigError
from mantagrid.platform.tracking import TrackerConfig

FRICTION_DESCRIPTION = (
    "sliding, torsional, rolling friction of the sheet; MuJoCo takes the larger of two "
    "touching surfaces' values, so a low sheet value lets each object's own friction "
    "(the catalogue's) govern its contact"
)


class SheetContact(ConfigModel):
    """How the sheet touches objects (both sheets)."""

    radius_m: float = Field(0.01, gt=0.0, le=0.05, description="contact radius of the sheet")
    contact_solref_timeconst_s: float = Field(
        0.004, gt=0.0, le=0.1, description="contact softness: smaller is stiffer"
    )
    friction: tuple[float, float, float] = Field(
        (0.1, 0.001, 0.0001), description=FRICTION_DESCRIPTION
    )


class TautSheet(SheetContact):
    """The first sheet (``--fabric taut``): the actuator span plus a margin, flat and taut
    at rest; all its sag is elastic stretch. Kept to compare with the paper's draped sheet.

    Measured on MuJoCo 4.0.0 (docs/architecture.md, "The taut sheet"): no tunnelling,
    objects settle on a level surface, a 2x2 platform runs faster than real time.
    """

    kind: Literal["taut"] = "taut"
    cells_per_module: int = Field(
        4, ge=1, le=20, description="mesh cells along one module side (vertices = cells + 1)"
    )
    margin_m: float = Field(
        0.1, ge=0.0, le=0.5, description="fabric beyond the outer actuators (1.2 m sheet on 2x2)"
    )
    areal_density_kg_m2: float = Field(0.15, gt=0.0, le=5.0, description="polyester ~150 g/m^2")
    young_pa: float = Field(5e5, gt=0.0, description="Young's modulus of the membrane model")
    poisson: float = Field(0.3, ge=0.0, lt=0.5)
    thickness_m: float = Field(1e-3, gt=0.0, le=0.01)
    damping: float = Field(0.01, ge=0.0, le=1.0, description="elastic damping of the membrane")


class DrapedSheet(SheetContact):
    """The paper's sheet: ``slack_ratio`` of cloth per actuator pitch, attached at every
    actuator top and hanging between them. The default sheet.

    The sheet's rest shape is the drape of an inextensible cloth (:mod:`mantagrid.cloth`,
    computed at ``drape_cells_per_module`` and cached); the simulated flex (at
    ``cells_per_module``) is built on that shape, so it is at rest there.

    The defaults are the sheet fitted to the paper's Table II (``mantagrid fabric
    calibrate``; ``data/fabric-calibration-2x2.yaml``, docs/fabric.md) at the converged 8
    cells per module: slack 1.3 (0.65 m of cloth per 0.5 m module; the paper's own 0.6 / 0.5
    moved the passive objects less than its hardware did), 0.10 kg/m^2, damping 0.1.
    :meth:`uncalibrated` is the paper's geometry before the fit (slack 1.2), the sheet the
    convergence and response studies and the fit's starting point use.
    """

    kind: Literal["draped"] = "draped"
    slack_ratio: float = Field(
        1.3, ge=1.0, le=1.5, description="cloth length per actuator pitch (paper: 0.6 / 0.5)"
    )
    cells_per_module: int = Field(8, ge=2, le=32, description="simulated mesh cells per module")
    drape_cells_per_module: int = Field(
        16, ge=2, le=64, description="resolution the rest shape is computed at"
    )
    areal_density_kg_m2: float = Field(
        0.10, ge=0.05, le=0.5, description="polyester fabric: 0.10 to 0.25 kg/m^2"
    )
    young_pa: float = Field(5e5, gt=0.0, description="Young's modulus of the membrane model")
    poisson: float = Field(0.3, ge=0.0, lt=0.5)
    thickness_m: float = Field(1e-3, gt=0.0, le=0.01)
    damping: float = Field(
        0.1, ge=0.0, le=1.0, description="elastic damping of the membrane (0 makes MuJoCo warn)"
    )
    elastic2d: Literal["stretch", "both"] = Field(
        "stretch", description="stretch only, or stretch and bending"
    )
    vertex_drag_per_s: float = Field(
        0.0, ge=0.0, le=50.0, description="drag on the sheet's vertices (-gamma m v): air, seams"
    )
    object_friction_scale: float = Field(
        1.0,
        ge=0.1,
        le=5.0,
        description="sheet-object friction: each object's catalogue friction times this",
    )

    @classmethod
    def uncalibrated(cls, **changes: object) -> DrapedSheet:
        """The paper's geometry before the fit: 0.6 m of cloth per 0.5 m module (slack 1.2),
        150 g/m^2, damping 0.001 (``changes`` over it)."""
        values: dict[str, object] = {
            "slack_ratio": 1.2,
            "areal_density_kg_m2": 0.15,
            "damping": 0.001,
            **changes,
        }
        return cls.model_validate(values)

    @model_validator(mode="after")
    def _drape_at_least_as_fine(self) -> DrapedSheet:
        if self.drape_cells_per_module < self.cells_per_module:
            raise ValueError("drape_cells_per_module must not be coarser than cells_per_module")
        return self


SheetConfig = Annotated[DrapedSheet | TautSheet, Field(discriminator="kind")]
SHEETS = ("draped", "taut")
DEFAULT_SHEET: Literal["draped"] = "draped"
"""The sheet a plain run gets: the paper's draped one as fitted to its Table II (the reach
executor's draped tuning, ``data/control-draped.yaml``, goes with it). ``--fabric taut`` is the
first sheet, kept to compare with."""
LOST_BELOW_REST_M = {"taut": 0.45, "draped": 0.6}
"""How far below rest height an object has fallen off, per sheet (the draped sheet hangs
about 0.2 m lower, so its objects rest lower)."""


class ActuatorConfig(ConfigModel):
    """The simulated linear actuators: a stiff position servo behind a first-order lag.

    The real actuators are steppers with a proportional position loop on an Arduino; the
    first-order filter with time constant ``timeconst_s`` stands for that loop's response.
    """

    omitted_when_none = frozenset({"max_speed_m_s"})

    kp_n_per_m: float = Field(20000.0, gt=0.0, description="servo stiffness")
    carriage_mass_kg: float = Field(0.2, gt=0.0, le=50.0)
    damping_ratio: float = Field(1.0, gt=0.0, le=5.0, description="servo damping ratio")
    timeconst_s: float = Field(0.05, ge=0.0, le=2.0, description="command filter (0 = none)")
    max_speed_m_s: float | None = Field(
        None,
        gt=0.0,
        le=10.0,
        description="speed limit (m/s; the firmware's is 0.15): the filter follows a "
        "reference that slews at most this fast (mantagrid.platform.actuator_speed); "
        "None: the filter alone, unlimited",
    )


class FabricPlatformConfig(ConfigModel):
    """Everything the fabric simulation needs besides the layout and the scene."""

    timestep_s: float = Field(0.001, gt=0.0, le=0.01, description="physics step (1 kHz)")
    control_period_s: float = Field(0.1, gt=0.0, le=10.0, description="one apply() (10 Hz)")
    rest_height_m: float = Field(0.7, gt=0.2, le=3.0)
    stroke_m: float = Field(0.2, gt=0.0, le=1.0, description="actuators move ±stroke")
    fabric: SheetConfig = Field(DrapedSheet(), description="the sheet: draped or taut")
    actuator: ActuatorConfig = ActuatorConfig()
    tracker: TrackerConfig = TrackerConfig()
    solver_iterations: int = Field(50, ge=1, le=1000)
    solver_tolerance: float = Field(1e-6, gt=0.0, le=1e-2)
    fabric_settle_s: float = Field(
        1.5, ge=0.0, le=20.0, description="fabric alone sags into shape before objects go on"
    )
    object_settle_s: float = Field(
        0.5, ge=0.0, le=20.0, description="objects seat on the fabric before time 0"
    )
    drop_height_m: float = Field(0.003, ge=0.0, le=0.2, description="gap when placing objects")
    lost_below_rest_m: float | None = Field(
        None,
        gt=0.0,
        description="an object this far below rest height has fallen off (default: per sheet)",
    )

    @property
    def lost_depth_m(self) -> float:
        """``lost_below_rest_m``, or the sheet's own default when it is not set."""
        if self.lost_below_rest_m is not None:
            return self.lost_below_rest_m
        return LOST_BELOW_REST_M[self.fabric.kind]

    @classmethod
    def taut(cls) -> FabricPlatformConfig:
        """The first, taut sheet with the settings its results were made with."""
        return cls(fabric=TautSheet())

    @classmethod
    def draped(cls) -> FabricPlatformConfig:
        """The paper's draped sheet as fitted to its Table II (the default)."""
        return cls(fabric=DrapedSheet())

    @classmethod
    def draped_uncalibrated(cls) -> FabricPlatformConfig:
        """The paper's draped geometry before the fit (:meth:`DrapedSheet.uncalibrated`)."""
        return cls(fabric=DrapedSheet.uncalibrated())

    @classmethod
    def for_sheet(cls, sheet: str | None = None) -> FabricPlatformConfig:
        """The default config of the sheet called ``sheet`` (``draped`` or ``taut``; None:
        the default sheet)."""
        sheet = sheet or DEFAULT_SHEET
        if sheet == "taut":
            return cls.taut()
        if sheet == "draped":
            return cls.draped()
        raise ConfigError(f"unknown fabric {sheet!r}; use {' or '.join(SHEETS)}")


def load_config(path: str | Path) -> FabricPlatformConfig:
    """A fabric backend config from YAML (any subset of the keys; errors name the key)."""
    data = read_yaml(path, "fabric config")
    if isinstance(data, Mapping) and "config" in data and "provenance" in data:
        data = data["config"]  # a calibration file: the config and how it was made
    return validate(FabricPlatformConfig, data if data is not None else {}, str(path))

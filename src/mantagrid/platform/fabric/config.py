"""Validated settings of the MuJoCo fabric simulation (pure data, no MuJoCo import)."""

from __future__ import annotations

from pydantic import Field

from mantagrid.configuration import ConfigModel
from mantagrid.platform.tracking import TrackerConfig


class FabricConfig(ConfigModel):
    """The fabric sheet: mesh resolution, elasticity, damping, contact.

    The defaults were measured on MuJoCo 4.0.0 (see docs/architecture.md, "Fabric model"):
    they keep every catalogue object on the sheet (no tunnelling), let objects settle on a
    level surface, and run a 2x2 platform faster than real time on one core.
    """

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
    radius_m: float = Field(
        0.01, gt=0.0, le=0.05, description="contact radius (thickness) of the sheet"
    )
    contact_solref_timeconst_s: float = Field(
        0.004, gt=0.0, le=0.1, description="contact softness: smaller is stiffer"
    )
    friction: tuple[float, float, float] = Field(
        (0.1, 0.001, 0.0001),
        description=(
            "sliding, torsional, rolling friction of the sheet; MuJoCo takes the larger of two "
            "touching surfaces' values, so a low sheet value lets each object's own friction "
            "(the catalogue's) govern its contact"
        ),
    )


class ActuatorConfig(ConfigModel):
    """The simulated linear actuators: a stiff position servo behind a first-order lag.

    The real actuators are steppers with a proportional position loop on an Arduino; the
    first-order filter with time constant ``timeconst_s`` stands for that loop's response.
    """

    kp_n_per_m: float = Field(20000.0, gt=0.0, description="servo stiffness")
    carriage_mass_kg: float = Field(0.2, gt=0.0, le=50.0)
    damping_ratio: float = Field(1.0, gt=0.0, le=5.0, description="servo damping ratio")
    timeconst_s: float = Field(0.05, ge=0.0, le=2.0, description="command filter (0 = none)")


class FabricPlatformConfig(ConfigModel):
    """Everything the fabric simulation needs besides the layout and the scene."""

    timestep_s: float = Field(0.001, gt=0.0, le=0.01, description="physics step (1 kHz)")
    control_period_s: float = Field(0.1, gt=0.0, le=10.0, description="one apply() (10 Hz)")
    rest_height_m: float = Field(0.7, gt=0.2, le=3.0)
    stroke_m: float = Field(0.2, gt=0.0, le=1.0, description="actuators move ±stroke")
    fabric: FabricConfig = FabricConfig()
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
    lost_below_rest_m: float = Field(
        0.45, gt=0.0, description="an object this far below rest height has fallen off"
    )

"""Parameters of the reduced-order surface model, and their YAML file.

The file is what ``mantagrid surface calibrate`` writes and the surface backend loads. The
package ships two, fitted to the fabric simulation of the paper's 2x2 geometry: the draped
sheet's (``mantagrid/data/surface-draped-2x2.yaml``, the default, as the fabric's default
sheet is the draped one) and the taut sheet's (``mantagrid/data/surface-2x2.yaml``); each
file's ``provenance`` block says how it was made.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field

from mantagrid.configuration import ConfigModel, read_yaml, validate
from mantagrid.errors import ConfigError

SHEET_PARAMS_PATHS = {
    "taut": "data/surface-2x2.yaml",
    "draped": "data/surface-draped-carry-2x2.yaml",
}
"""The shipped parameters per fabric sheet: the taut sheet's, and the draped sheet's (fitted
to the fabric's draped sheet as calibrated against the paper, ``fabric-draped-fitted.yaml``,
with its cloth's sideways motion; since 0.7. The draped sheet's without that motion, the
default until 0.6, is ``data/surface-draped-2x2.yaml``)."""
DEFAULT_SURFACE_SHEET = "draped"
"""The sheet whose parameters the surface backend runs unless told: the fabric backend's
default sheet (``platform.fabric.config.DEFAULT_SHEET``; a test keeps the two equal)."""
DEFAULT_PARAMS_PATH = SHEET_PARAMS_PATHS[DEFAULT_SURFACE_SHEET]


class SurfaceParams(ConfigModel):
    """The sag of the sheet and the corrections that make objects move like on it.

    Sag is measured downwards from the plane through a module's corners (metres). Each
    boundary between two actuators hangs as a parabola of depth ``inner_edge_sag_m`` (a
    boundary shared by two modules) or ``outer_edge_sag_m`` (the platform's outer boundary,
    pulled taut by the hanging margin); the module's interior adds a bump of depth
    ``interior_sag_m`` at its centre. Stretching the sheet (tilting) tightens it: every sag
    is multiplied by ``exp(-stretch_gain * strain)`` where strain is the relative length
    increase of the chord it hangs from.
    """

    inner_edge_sag_m: float = Field(0.022, ge=0.0, le=0.2)
    outer_edge_sag_m: float = Field(0.002, ge=0.0, le=0.2)
    interior_sag_m: float = Field(
        0.005,
        ge=-0.5,
        le=0.5,
        description="depth of the interior bump at a module's centre, added to the blend of "
        "its four boundaries (negative: the centre hangs less deep than that blend, as a "
        "draped sheet's does)",
    )
    edge_profile_exponent: float = Field(
        1.0, gt=0.0, le=4.0, description="edge sag shape (4t(1-t))^p; 1 is a parabola"
    )
    interior_profile_exponent: float = Field(
        1.0, gt=0.0, le=4.0, description="interior bump shape; below 1 is flatter at the top"
    )
    stretch_gain: float = Field(30.0, ge=0.0, le=1000.0)
    slack_ratio: float | None = Field(
        None,
        gt=1.0,
        le=3.0,
        description="cloth length per module pitch of a draped sheet: every boundary then "
        "hangs as the catenary of that much cloth through its two actuator tops (its depth "
        "below the chord from the actuators' heights, the edge sags and stretch_gain "
        "unused), and the interior bump shrinks with the module's boundaries; None: the "
        "taut sheet's fitted edge sags, tightened by exp(-stretch_gain * strain)",
    )
    cross_stretch: float = Field(
        0.5, ge=0.0, le=1.0, description="share of the neighbouring modules' strain in a boundary's"
    )
    margin_m: float = Field(
        0.05, ge=0.0, le=0.5, description="skirt beyond the outer actuators, then no sheet"
    )
    margin_droop: float = Field(
        2.0,
        ge=0.0,
        le=10.0,
        description="drop of the skirt per metre outwards (the fabric's margin hangs as a "
        "curtain: an object that crosses the outer boundary falls)",
    )
    contact_offset_m: float = Field(
        0.01, ge=0.0, le=0.05, description="objects rest this far above the mid-surface"
    )
    cloth_carry_gain: float = Field(
        0.0,
        ge=0.0,
        le=5.0,
        description="the cloth's sideways motion (surface/carry.py): a material point moves "
        "towards a rising actuator by gain * exp(-r / cloth_carry_length_m) per metre of "
        "the actuator's rise, r its distance from the actuator; the contact tiles move with "
        "it, so that friction carries the objects as the draped cloth does; 0: off (a height "
        "field only tilts)",
    )
    cloth_carry_length_m: float = Field(
        0.25, gt=0.0, le=2.0, description="decay length of the cloth's sideways motion"
    )
    linear_damping_per_s: dict[str, float] = Field(
        default_factory=dict,
        description="per object name: translational damping / mass (1/s), fitted to the fabric",
    )
    default_linear_damping_per_s: float = Field(0.0, ge=0.0, le=100.0)
    object_friction: dict[str, tuple[float, float, float]] = Field(
        default_factory=dict,
        description="per object name: (sliding, torsional, rolling) friction against the "
        "surface, fitted to the fabric; objects not listed use the catalogue's",
    )
    provenance: dict[str, Any] = Field(default_factory=dict)

    def damping_for(self, object_name: str) -> float:
        return float(self.linear_damping_per_s.get(object_name, self.default_linear_damping_per_s))

    def friction_for(
        self, object_name: str, catalogue: tuple[float, float, float]
    ) -> tuple[float, float, float]:
        value = self.object_friction.get(object_name)
        return catalogue if value is None else (float(value[0]), float(value[1]), float(value[2]))


def load_params(path: str | Path) -> SurfaceParams:
    """Read a parameter file; errors name the file and the key."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"surface parameter file {path} does not exist")
    return validate(SurfaceParams, read_yaml(path, "surface parameter file"), str(path))


def default_params() -> SurfaceParams:
    """The calibrated parameters the surface backend runs by default: those fitted to the
    fabric's default sheet (the draped one, 2x2 paper geometry)."""
    return sheet_params(DEFAULT_SURFACE_SHEET)


def sheet_params(sheet: str) -> SurfaceParams:
    """The shipped parameters fitted to the fabric's ``sheet`` (``taut`` or ``draped``)."""
    path = SHEET_PARAMS_PATHS.get(sheet)
    if path is None:
        raise ConfigError(
            f"no surface parameters for the sheet {sheet!r}; known: {', '.join(SHEET_PARAMS_PATHS)}"
        )
    text = resources.files("mantagrid").joinpath(path).read_text()
    return validate(SurfaceParams, yaml.safe_load(text), f"mantagrid/{path}")


def save_params(params: SurfaceParams, path: str | Path) -> Path:
    """Write ``params`` as YAML (parent folders are created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(params.model_dump(), sort_keys=False))
    return path

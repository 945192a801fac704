"""The object catalogue (the paper's Table I) and custom objects, as plain data.

Sizes are stored the way a physics engine needs them (SI units):

- ``sphere``: ``(radius,)``
- ``box``: half edge lengths ``(hx, hy, hz)``
- ``cylinder``: ``(radius, half_length)``; ``lying=True`` puts the axis along x (it can roll),
  ``lying=False`` stands it on a flat face (a puck)
- ``ellipsoid``: semi-axes ``(ax, ay, az)``

A custom object comes from a spec string ``NAME[:key=value,...]`` where NAME is a catalogue
entry (whose values the keys override) or a base shape (``sphere``, ``box``, ``cylinder``,
``ellipsoid``; then the size and mass keys are required), or from a YAML file holding one
mapping or a list of mappings with the same keys plus ``shape`` (see :func:`load_objects`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator

from mantagrid.configuration import ConfigModel, read_yaml, validate
from mantagrid.errors import ObjectSpecError, UnknownObjectError

SHAPES = ("sphere", "box", "cylinder", "ellipsoid")

DEFAULT_FRICTION = (0.5, 0.005, 0.002)
"""Sliding, torsional and rolling friction (DESIGN §5: objects settle with these)."""

PRINTED_FRICTION = (0.25, 0.005, 0.002)
"""3-D printed plastic (PLA) on polyester: slides once the slope passes about 14°."""


@dataclass(frozen=True)
class ObjectSpec:
    """One manipulated object: its shape, size, mass and contact friction."""

    name: str
    shape: str
    size: tuple[float, ...]
    mass_kg: float
    lying: bool = False
    friction: tuple[float, float, float] = DEFAULT_FRICTION
    description: str = ""

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ObjectSpecError(f"unknown shape {self.shape!r}: allowed {', '.join(SHAPES)}")
        expected = {"sphere": 1, "box": 3, "cylinder": 2, "ellipsoid": 3}[self.shape]
        if len(self.size) != expected:
            raise ObjectSpecError(
                f"object {self.name!r}: a {self.shape} needs {expected} size values, "
                f"got {len(self.size)}"
            )
        for value in self.size:
            if not (math.isfinite(value) and 0.001 <= value <= 0.5):
                raise ObjectSpecError(
                    f"object {self.name!r}: size {value!r} m out of range (0.001 to 0.5 m)"
                )
        if not (math.isfinite(self.mass_kg) and 0.0005 <= self.mass_kg <= 20.0):
            raise ObjectSpecError(
                f"object {self.name!r}: mass {self.mass_kg!r} kg out of range (0.0005 to 20 kg)"
            )
        if len(self.friction) != 3 or not all(
            math.isfinite(f) and 0.0 <= f <= 5.0 for f in self.friction
        ):
            raise ObjectSpecError(
                f"object {self.name!r}: friction must be three numbers in [0, 5], "
                f"got {self.friction!r}"
            )
        if not self.name or any(ch.isspace() for ch in self.name):
            raise ObjectSpecError(f"object name {self.name!r} must be non-empty with no spaces")

    @property
    def extent_m(self) -> float:
        """The object's largest horizontal extent in its default pose, at any yaw: the
        diameter of :attr:`footprint_radius_m`'s circle (a box's diagonal)."""
        return 2.0 * self.footprint_radius_m

    @property
    def half_height_m(self) -> float:
        """Height of the centre above a flat support when resting in its default pose."""
        if self.shape == "sphere":
            return self.size[0]
        if self.shape == "box":
            return self.size[2]
        if self.shape == "cylinder":
            return self.size[0] if self.lying else self.size[1]
        return self.size[2]

    @property
    def footprint_radius_m(self) -> float:
        """Radius of a circle in the xy plane that covers the object in its default pose."""
        if self.shape == "sphere":
            return self.size[0]
        if self.shape == "box":
            return math.hypot(self.size[0], self.size[1])
        if self.shape == "cylinder":
            return math.hypot(self.size[1], self.size[0]) if self.lying else self.size[0]
        return max(self.size[0], self.size[1])

    def describe_size(self) -> str:
        """Human-readable size in centimetres."""
        s = [v * 100 for v in self.size]
        if self.shape == "sphere":
            return f"diameter {2 * s[0]:.1f} cm"
        if self.shape == "box":
            return f"{2 * s[0]:.1f} x {2 * s[1]:.1f} x {2 * s[2]:.1f} cm"
        if self.shape == "cylinder":
            pose = "lying" if self.lying else "standing"
            return f"diameter {2 * s[0]:.1f} cm, length {2 * s[1]:.1f} cm, {pose}"
        return f"axes {2 * s[0]:.1f} x {2 * s[1]:.1f} x {2 * s[2]:.1f} cm"

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "shape": self.shape,
            "size_m": list(self.size),
            "mass_kg": self.mass_kg,
            "lying": self.lying,
            "friction": list(self.friction),
            "description": self.description,
        }


# The paper's Table I. Where the paper gives a range (apple 5-7 cm, egg 4.1-6.2 cm) the
# shape takes the range's ends as its axes.
CATALOGUE: dict[str, ObjectSpec] = {
    spec.name: spec
    for spec in (
        ObjectSpec("sphere", "sphere", (0.0225,), 0.032, description="moulded ball, 4.5 cm"),
        ObjectSpec(
            "cube",
            "box",
            (0.021, 0.021, 0.021),
            0.031,
            friction=PRINTED_FRICTION,
            description="FDM printed cube, 4.2 cm",
        ),
        ObjectSpec(
            "puck",
            "cylinder",
            (0.035, 0.0125),
            0.026,
            lying=False,
            friction=PRINTED_FRICTION,
            description="FDM printed disk, 7 cm x 2.5 cm (the paper's 'disk')",
        ),
        ObjectSpec(
            "apple",
            "ellipsoid",
            (0.035, 0.033, 0.03),
            0.1204,
            description="apple, diameter 5-7 cm (a slightly flattened near-sphere)",
        ),
        ObjectSpec(
            "cylinder",
            "cylinder",
            (0.015, 0.065),
            0.0713,
            lying=True,
            description="hand-sanitiser spray bottle, 3 x 13 cm, lying on its side",
        ),
        ObjectSpec(
            "egg",
            "ellipsoid",
            (0.031, 0.0205, 0.0205),
            0.0612,
            description="egg, 4.1-6.2 cm, lying on its side",
        ),
        ObjectSpec(
            "dice",
            "box",
            (0.0075, 0.0075, 0.0075),
            0.005,
            friction=PRINTED_FRICTION,
            description="moulded die, 1.5 cm",
        ),
    )
}

ALIASES: dict[str, str] = {"disk": "puck", "disc": "puck", "ball": "sphere", "die": "dice"}


def catalogue_names() -> list[str]:
    return list(CATALOGUE)


KINDRED: dict[tuple[str, bool], str] = {
    ("sphere", False): "sphere",
    ("ellipsoid", False): "egg",
    ("box", False): "cube",
    ("cylinder", False): "puck",
    ("cylinder", True): "cylinder",
}
"""(shape, lying) -> the catalogue object that moves like it: a sphere rolls, a box slides,
a standing cylinder slides like the puck, a lying one rolls like the cylinder."""


def kindred_name(spec: ObjectSpec) -> str:
    """The catalogue object whose per-object settings (gains, schedules) an object not in a
    table takes: itself for a catalogue name, else the catalogue object of its shape."""
    if spec.name in CATALOGUE:
        return spec.name
    return KINDRED.get((spec.shape, spec.lying), spec.shape)


def get_object(name: str) -> ObjectSpec:
    """A catalogue entry by name or alias."""
    key = ALIASES.get(name.strip().lower(), name.strip().lower())
    try:
        return CATALOGUE[key]
    except KeyError:
        raise UnknownObjectError(
            f"unknown object {name!r}: known objects are {', '.join(CATALOGUE)} "
            f"(aliases {', '.join(ALIASES)}), or a spec such as sphere:radius=0.03,mass=0.06"
        ) from None


_SIZE_KEYS = {
    "sphere": {"radius", "diameter"},
    "box": {"size", "sx", "sy", "sz"},
    "cylinder": {"radius", "diameter", "height", "length", "lying"},
    "ellipsoid": {"rx", "ry", "rz", "dx", "dy", "dz"},
}
_COMMON_KEYS = {"mass", "mass_g", "friction", "name", "description"}
_SYNONYMS = (("radius", "diameter"), ("height", "length"), ("rx", "dx"), ("ry", "dy"), ("rz", "dz"))
"""Keys that set the same dimension: giving both would let one win silently."""


class ObjectKeys(ConfigModel):
    """The keys of a custom object (a spec string's ``key=value`` pairs or a YAML mapping);
    which size keys a shape takes is checked by :func:`object_from_mapping`."""

    shape: Literal["sphere", "box", "cylinder", "ellipsoid"] | None = None
    name: str | None = None
    description: str | None = None
    mass: float | None = Field(None, description="kg")
    mass_g: float | None = Field(None, description="g")
    friction: tuple[float, ...] | None = Field(
        None, description="sliding, or sliding torsional rolling"
    )
    radius: float | None = None
    diameter: float | None = None
    height: float | None = None
    length: float | None = None
    lying: bool | None = None
    size: float | None = Field(None, description="a cube's edge")
    sx: float | None = None
    sy: float | None = None
    sz: float | None = None
    rx: float | None = None
    ry: float | None = None
    rz: float | None = None
    dx: float | None = None
    dy: float | None = None
    dz: float | None = None

    @field_validator("shape", mode="before")
    @classmethod
    def _lower(cls, value: Any) -> Any:
        return value.strip().lower() if isinstance(value, str) else value

    @field_validator("friction", mode="before")
    @classmethod
    def _friction(cls, value: Any) -> Any:
        parts = value if isinstance(value, (list, tuple)) else str(value).replace(";", " ").split()
        if len(parts) not in (1, 3):
            raise ValueError("takes one value (sliding) or three")
        return parts


def _half(value: float | None) -> float | None:
    return None if value is None else value / 2


def _sphere_size(keys: ObjectKeys, size: list[float] | None) -> list[float]:
    radius = keys.radius if keys.radius is not None else _half(keys.diameter)
    if radius is not None:
        return [radius]
    if size is None:
        raise ObjectSpecError("a custom sphere needs radius or diameter")
    return size


def _box_size(keys: ObjectKeys, size: list[float] | None) -> list[float]:
    if keys.size is not None:
        size = [keys.size / 2] * 3
    edges = (keys.sx, keys.sy, keys.sz)
    if size is None:
        if any(edge is None for edge in edges):
            raise ObjectSpecError("a custom box needs size, or all of sx, sy, sz")
        size = [0.0, 0.0, 0.0]
    for i, edge in enumerate(edges):
        if edge is not None:
            size[i] = edge / 2
    return size


def _cylinder_size(keys: ObjectKeys, size: list[float] | None) -> list[float]:
    radius = keys.radius if keys.radius is not None else _half(keys.diameter)
    half_length = _half(keys.height if keys.height is not None else keys.length)
    if size is None and radius is None:
        raise ObjectSpecError("a custom cylinder needs radius or diameter")
    if size is None and half_length is None:
        raise ObjectSpecError("a custom cylinder needs height or length")
    current = size or [0.0, 0.0]
    return [
        radius if radius is not None else current[0],
        half_length if half_length is not None else current[1],
    ]


def _ellipsoid_size(keys: ObjectKeys, size: list[float] | None) -> list[float]:
    axes: list[float | None] = list(size) if size is not None else [None, None, None]
    for i, (radius, diameter) in enumerate(
        ((keys.rx, keys.dx), (keys.ry, keys.dy), (keys.rz, keys.dz))
    ):
        if radius is not None:
            axes[i] = radius
        elif diameter is not None:
            axes[i] = diameter / 2
    if any(v is None for v in axes):
        raise ObjectSpecError("a custom ellipsoid needs rx, ry, rz (or dx, dy, dz)")
    return [float(v) for v in axes if v is not None]


_SIZES = {
    "sphere": _sphere_size,
    "box": _box_size,
    "cylinder": _cylinder_size,
    "ellipsoid": _ellipsoid_size,
}


def _mass(keys: ObjectKeys, base: ObjectSpec | None, shape: str) -> float:
    if keys.mass is not None and keys.mass_g is not None:
        raise ObjectSpecError("give mass (kg) or mass_g (g), not both")
    if keys.mass is not None:
        return keys.mass
    if keys.mass_g is not None:
        return keys.mass_g / 1000
    if base is not None:
        return base.mass_kg
    raise ObjectSpecError(f"a custom {shape} needs mass (kg) or mass_g (g)")


def _friction(keys: ObjectKeys, base: ObjectSpec | None) -> tuple[float, float, float]:
    friction = base.friction if base is not None else DEFAULT_FRICTION
    if keys.friction is None:
        return friction
    if len(keys.friction) == 1:
        return (keys.friction[0], friction[1], friction[2])
    return (keys.friction[0], keys.friction[1], keys.friction[2])


def _description(keys: ObjectKeys, base: ObjectSpec | None, shape: str, changed: bool) -> str:
    if keys.description is not None:
        return keys.description
    if base is not None and not changed:
        return base.description
    if base is not None:
        return f"custom {shape} based on the catalogue's {base.name}"
    return f"custom {shape}"


def object_from_mapping(
    values: Mapping[str, Any], base: ObjectSpec | None = None, source: str = "object"
) -> ObjectSpec:
    """Build an object from keys (see module docs), optionally overriding a catalogue entry;
    errors start with ``source``."""
    keys = validate(ObjectKeys, values, source, ObjectSpecError)
    shape = keys.shape or (base.shape if base is not None else "")
    if shape not in SHAPES:
        raise ObjectSpecError(f"unknown shape {shape!r}: allowed {', '.join(SHAPES)}")
    given = set(keys.model_fields_set)
    allowed = _SIZE_KEYS[shape] | _COMMON_KEYS | {"shape"}
    unknown = sorted(given - allowed)
    if unknown:
        raise ObjectSpecError(
            f"unknown key(s) {', '.join(unknown)} for a {shape}: "
            f"allowed {', '.join(sorted(allowed))}"
        )
    for first, second in _SYNONYMS:
        if {first, second} <= given:
            raise ObjectSpecError(f"{source}: give {first} or {second}, not both")
    size = list(base.size) if base is not None and base.shape == shape else None
    lying = keys.lying if keys.lying is not None else (base.lying if base is not None else False)
    changed = bool(given - {"shape", "name", "description"})
    default_name = base.name if base is not None else shape
    return ObjectSpec(
        name=(keys.name if keys.name is not None else default_name).strip(),
        shape=shape,
        size=tuple(float(v) for v in _SIZES[shape](keys, size)),
        mass_kg=_mass(keys, base, shape),
        lying=lying,
        friction=_friction(keys, base),
        description=_description(keys, base, shape, changed),
    )


def parse_object(text: str) -> ObjectSpec:
    """A catalogue name (``egg``), or ``NAME:key=value,...`` (``sphere:radius=0.03,mass=0.06``)."""
    text = text.strip()
    if not text:
        raise ObjectSpecError("empty object specification")
    name, _, params = text.partition(":")
    name = name.strip().lower()
    values: dict[str, Any] = {}
    if params.strip():
        for item in params.split(","):
            key, sep, value = item.partition("=")
            if not sep or not key.strip() or not value.strip():
                raise ObjectSpecError(
                    f"malformed object spec {text!r}: expected NAME:key=value,key=value"
                )
            key = key.strip().lower()
            if key in values:
                raise ObjectSpecError(f"malformed object spec {text!r}: {key} is given twice")
            values[key] = value.strip()
    elif ":" in text:
        raise ObjectSpecError(f"malformed object spec {text!r}: nothing after ':'")
    key = ALIASES.get(name, name)
    if key in CATALOGUE:
        base = CATALOGUE[key]
        return base if not values else object_from_mapping(values, base, f"object spec {text!r}")
    if name in SHAPES:
        if not values:
            raise ObjectSpecError(f"a custom {name} needs its size and mass, e.g. {name}:...")
        return object_from_mapping({"shape": name, **values}, None, f"object spec {text!r}")
    raise UnknownObjectError(
        f"unknown object {name!r}: known objects are {', '.join(CATALOGUE)}; "
        f"custom shapes are {', '.join(SHAPES)} (e.g. sphere:radius=0.03,mass=0.06)"
    )


def load_objects(path: str | Path) -> list[ObjectSpec]:
    """Objects from a YAML file: one mapping or a list of mappings.

    Each mapping has ``shape`` (or ``base``: a catalogue name to start from) and the keys of a
    spec string, for example ``{name: big-ball, shape: sphere, radius: 0.04, mass_g: 80}``.
    """
    file = Path(path)
    if not file.exists():
        raise ObjectSpecError(f"object file {file} does not exist")
    data = read_yaml(file, "object file", ObjectSpecError)
    if data is None:
        return []
    entries = data if isinstance(data, list) else [data]
    objects = []
    for index, entry in enumerate(entries):
        if not isinstance(entry, Mapping):
            raise ObjectSpecError(f"object file {file}: entry {index} is not a mapping")
        entry = dict(entry)
        base_name = entry.pop("base", None)
        base = get_object(str(base_name)) if base_name is not None else None
        try:
            objects.append(object_from_mapping(entry, base=base))
        except ObjectSpecError as err:
            raise ObjectSpecError(f"object file {file}, entry {index}: {err}") from None
    return objects


def resolve_object(text: str) -> ObjectSpec:
    """An object from a catalogue name, a spec string, or a path to a YAML file (first entry)."""
    if text.endswith((".yaml", ".yml")):
        objects = load_objects(text)
        if not objects:
            raise ObjectSpecError(f"object file {text} holds no object")
        return objects[0]
    return parse_object(text)


def with_name(spec: ObjectSpec, name: str) -> ObjectSpec:
    """The same object under another name (scenes need unique names)."""
    return replace(spec, name=name)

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
from typing import Any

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


def _number(key: str, value: Any) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ObjectSpecError(f"bad value for {key}: {value!r} is not a number") from None
    if not math.isfinite(number):
        raise ObjectSpecError(f"bad value for {key}: {value!r} is not finite")
    return number


def _boolean(key: str, value: Any) -> bool:
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in {"1", "true", "yes", "on"}:
        return True
    if text in {"0", "false", "no", "off"}:
        return False
    raise ObjectSpecError(f"bad value for {key}: {value!r} is not true/false")


def object_from_mapping(values: Mapping[str, Any], base: ObjectSpec | None = None) -> ObjectSpec:
    """Build an object from keys (see module docs), optionally overriding a catalogue entry."""
    shape = str(values.get("shape", base.shape if base else "")).strip().lower()
    if shape not in SHAPES:
        raise ObjectSpecError(f"unknown shape {shape!r}: allowed {', '.join(SHAPES)}")
    allowed = _SIZE_KEYS[shape] | _COMMON_KEYS | {"shape"}
    unknown = sorted(set(values) - allowed)
    if unknown:
        raise ObjectSpecError(
            f"unknown key(s) {', '.join(unknown)} for a {shape}: "
            f"allowed {', '.join(sorted(allowed))}"
        )
    keys = {k: v for k, v in values.items() if k not in {"shape", "name", "description"}}
    num = {k: _number(k, v) for k, v in keys.items() if k not in {"lying", "friction"}}
    size = list(base.size) if base is not None and base.shape == shape else None
    lying = base.lying if base is not None else False

    def need(*alternatives: str) -> None:
        if size is None and not any(k in num for k in alternatives):
            raise ObjectSpecError(f"a custom {shape} needs {' or '.join(alternatives)}")

    if shape == "sphere":
        need("radius", "diameter")
        radius = num.get("radius", num["diameter"] / 2 if "diameter" in num else None)
        size = [radius] if radius is not None else size
    elif shape == "box":
        if size is None and all(k in num for k in ("sx", "sy", "sz")):
            size = [num["sx"] / 2, num["sy"] / 2, num["sz"] / 2]
        if "size" in num:
            size = [num["size"] / 2] * 3
        for i, key in enumerate(("sx", "sy", "sz")):
            if key in num:
                if size is None:
                    raise ObjectSpecError("a custom box needs size, or all of sx, sy, sz")
                size[i] = num[key] / 2
        if size is None:
            if all(k in num for k in ("sx", "sy", "sz")):
                size = [num["sx"] / 2, num["sy"] / 2, num["sz"] / 2]
            else:
                raise ObjectSpecError("a custom box needs size, or all of sx, sy, sz")
    elif shape == "cylinder":
        need("radius", "diameter")
        need("height", "length")
        cur = size or [0.0, 0.0]
        if "radius" in num or "diameter" in num:
            cur[0] = num.get("radius", num.get("diameter", 0.0) / 2)
        if "height" in num or "length" in num:
            cur[1] = num.get("height", num.get("length", 0.0)) / 2
        size = cur
        if "lying" in keys:
            lying = _boolean("lying", keys["lying"])
    else:
        axes: list[float | None] = list(size) if size is not None else [None, None, None]
        for i, axis in enumerate("xyz"):
            if f"r{axis}" in num:
                axes[i] = num[f"r{axis}"]
            elif f"d{axis}" in num:
                axes[i] = num[f"d{axis}"] / 2
        if any(v is None for v in axes):
            raise ObjectSpecError("a custom ellipsoid needs rx, ry, rz (or dx, dy, dz)")
        size = [float(v) for v in axes if v is not None]
    if size is None:
        raise ObjectSpecError(f"a custom {shape} needs its size")

    if "mass" in num and "mass_g" in num:
        raise ObjectSpecError("give mass (kg) or mass_g (g), not both")
    if "mass" in num:
        mass = num["mass"]
    elif "mass_g" in num:
        mass = num["mass_g"] / 1000
    elif base is not None:
        mass = base.mass_kg
    else:
        raise ObjectSpecError(f"a custom {shape} needs mass (kg) or mass_g (g)")

    friction = base.friction if base is not None else DEFAULT_FRICTION
    if "friction" in keys:
        raw = keys["friction"]
        parts = raw if isinstance(raw, (list, tuple)) else str(raw).replace(";", " ").split()
        values_f = [_number("friction", p) for p in parts]
        if len(values_f) == 1:
            friction = (values_f[0], friction[1], friction[2])
        elif len(values_f) == 3:
            friction = (values_f[0], values_f[1], values_f[2])
        else:
            raise ObjectSpecError("friction takes one value (sliding) or three")
    default_name = base.name if base is not None else shape
    name = str(values.get("name", default_name)).strip()
    if "description" in values:
        description = str(values["description"])
    elif base is not None and not keys:
        description = base.description
    elif base is not None:
        description = f"custom {shape} based on the catalogue's {base.name}"
    else:
        description = f"custom {shape}"
    return ObjectSpec(
        name=name,
        shape=shape,
        size=tuple(float(v) for v in size if v is not None),
        mass_kg=mass,
        lying=lying,
        friction=friction,
        description=description,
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
            values[key.strip().lower()] = value.strip()
    elif ":" in text:
        raise ObjectSpecError(f"malformed object spec {text!r}: nothing after ':'")
    key = ALIASES.get(name, name)
    if key in CATALOGUE:
        base = CATALOGUE[key]
        return base if not values else object_from_mapping(values, base=base)
    if name in SHAPES:
        if not values:
            raise ObjectSpecError(f"a custom {name} needs its size and mass, e.g. {name}:...")
        return object_from_mapping({"shape": name, **values})
    raise UnknownObjectError(
        f"unknown object {name!r}: known objects are {', '.join(CATALOGUE)}; "
        f"custom shapes are {', '.join(SHAPES)} (e.g. sphere:radius=0.03,mass=0.06)"
    )


def load_objects(path: str | Path) -> list[ObjectSpec]:
    """Objects from a YAML file: one mapping or a list of mappings.

    Each mapping has ``shape`` (or ``base``: a catalogue name to start from) and the keys of a
    spec string, for example ``{name: big-ball, shape: sphere, radius: 0.04, mass_g: 80}``.
    """
    import yaml

    file = Path(path)
    try:
        data = yaml.safe_load(file.read_text())
    except FileNotFoundError:
        raise ObjectSpecError(f"object file {file} does not exist") from None
    except yaml.YAMLError as err:
        raise ObjectSpecError(f"object file {file} is not valid YAML: {err}") from None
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

"""The object catalogue (Table I), spec strings and YAML object files (mantagrid.objects)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mantagrid.errors import ConfigError, ObjectSpecError, UnknownObjectError
from mantagrid.objects import (
    CATALOGUE,
    ObjectSpec,
    catalogue_names,
    get_object,
    load_objects,
    object_from_mapping,
    parse_object,
    resolve_object,
    with_name,
)

# ---------------------------------------------------------------------------- Table I

# name: (mass in g, shape, full extents in cm along the object's own axes)
TABLE_I = {
    "sphere": (32.0, "sphere", (4.5,)),
    "cube": (31.0, "box", (4.2, 4.2, 4.2)),
    "puck": (26.0, "cylinder", (7.0, 2.5)),  # diameter x thickness
    "cylinder": (71.3, "cylinder", (3.0, 13.0)),  # diameter x length
    "dice": (5.0, "box", (1.5, 1.5, 1.5)),
}


def test_catalogue_holds_the_seven_objects() -> None:
    assert set(catalogue_names()) == {
        "sphere",
        "cube",
        "puck",
        "apple",
        "cylinder",
        "egg",
        "dice",
    }
    for name, spec in CATALOGUE.items():
        assert spec.name == name
        assert spec.description


@pytest.mark.parametrize("name", sorted(TABLE_I))
def test_table_i_masses_and_sizes(name: str) -> None:
    mass_g, shape, extents_cm = TABLE_I[name]
    spec = get_object(name)
    assert spec.shape == shape
    assert spec.mass_kg == pytest.approx(mass_g / 1000)
    if shape == "sphere":
        assert 2 * spec.size[0] * 100 == pytest.approx(extents_cm[0])
    elif shape == "box":
        assert [2 * s * 100 for s in spec.size] == pytest.approx(list(extents_cm))
    else:  # cylinder: (radius, half length)
        assert 2 * spec.size[0] * 100 == pytest.approx(extents_cm[0])
        assert 2 * spec.size[1] * 100 == pytest.approx(extents_cm[1])


def test_apple_is_a_near_sphere_ellipsoid() -> None:
    apple = get_object("apple")
    assert apple.shape == "ellipsoid"
    assert apple.mass_kg == pytest.approx(0.1204)
    diameters_cm = [2 * s * 100 for s in apple.size]
    assert all(5.0 - 1e-9 <= d <= 7.0 + 1e-9 for d in diameters_cm)
    assert max(apple.size) / min(apple.size) < 1.25


def test_egg_is_an_elongated_ellipsoid() -> None:
    egg = get_object("egg")
    assert egg.shape == "ellipsoid"
    assert egg.mass_kg == pytest.approx(0.0612)
    diameters_cm = sorted(2 * s * 100 for s in egg.size)
    assert diameters_cm[0] == pytest.approx(4.1)
    assert diameters_cm[-1] == pytest.approx(6.2)


def test_puck_stands_and_cylinder_lies() -> None:
    puck, cylinder = get_object("puck"), get_object("cylinder")
    assert not puck.lying
    assert puck.half_height_m == pytest.approx(0.0125)
    assert cylinder.lying
    assert cylinder.half_height_m == pytest.approx(0.015)


def test_half_heights_and_footprints_are_positive() -> None:
    for spec in CATALOGUE.values():
        assert spec.half_height_m > 0
        assert spec.footprint_radius_m > 0
        assert spec.describe_size()
        d = spec.to_dict()
        assert d["name"] == spec.name and d["shape"] == spec.shape


@pytest.mark.parametrize(
    ("alias", "name"),
    [("disk", "puck"), ("disc", "puck"), ("ball", "sphere"), ("die", "dice"), (" EGG ", "egg")],
)
def test_aliases(alias: str, name: str) -> None:
    assert get_object(alias) is CATALOGUE[name]
    assert parse_object(alias) is CATALOGUE[name]


def test_unknown_catalogue_name() -> None:
    with pytest.raises(UnknownObjectError, match="known objects"):
        get_object("banana")
    with pytest.raises(UnknownObjectError):
        parse_object("banana")
    with pytest.raises(UnknownObjectError):
        parse_object("banana:radius=0.02,mass=0.1")
    assert issubclass(UnknownObjectError, ConfigError)


def test_with_name() -> None:
    renamed = with_name(get_object("egg"), "egg-2")
    assert renamed.name == "egg-2"
    assert renamed.size == get_object("egg").size


# ---------------------------------------------------------------------------- spec strings


def test_sphere_spec() -> None:
    spec = parse_object("sphere:radius=0.03,mass=0.06")
    assert spec.shape == "sphere"
    assert spec.size == (0.03,)
    assert spec.mass_kg == pytest.approx(0.06)


def test_sphere_by_diameter_and_friction() -> None:
    spec = parse_object("sphere:diameter=0.05,mass=0.1,friction=0.3;0.01;0.001")
    assert spec.size == (0.025,)
    assert spec.friction == (0.3, 0.01, 0.001)
    single = parse_object("sphere:radius=0.02,mass=0.1,friction=0.8")
    assert single.friction[0] == 0.8


def test_catalogue_overrides_keep_the_rest() -> None:
    egg = get_object("egg")
    heavy = parse_object("egg:mass_g=70")
    assert heavy.mass_kg == pytest.approx(0.07)
    assert heavy.size == egg.size
    assert heavy.name == "egg"
    wide = parse_object("cube:sx=0.05")
    assert wide.size == pytest.approx((0.025, 0.021, 0.021))
    assert wide.mass_kg == get_object("cube").mass_kg
    lying = parse_object("puck:lying=yes")
    assert lying.lying
    assert lying.half_height_m == pytest.approx(0.035)
    named = parse_object("dice:name=die-2")
    assert named.name == "die-2"


def test_box_spec() -> None:
    spec = parse_object("box:size=0.05,mass_g=40")
    assert spec.shape == "box"
    assert spec.size == pytest.approx((0.025, 0.025, 0.025))
    assert spec.mass_kg == pytest.approx(0.04)


def test_box_spec_by_three_edges() -> None:
    spec = parse_object("box:sx=0.02,sy=0.03,sz=0.04,mass=0.05")
    assert spec.size == pytest.approx((0.01, 0.015, 0.02))


def test_cylinder_spec() -> None:
    spec = parse_object("cylinder:radius=0.02,height=0.1,mass=0.1")
    assert spec.shape == "cylinder"
    assert spec.size == pytest.approx((0.02, 0.05))
    assert spec.mass_kg == pytest.approx(0.1)
    standing = parse_object("cylinder:diameter=0.04,length=0.1,mass=0.1,lying=false")
    assert standing.size == pytest.approx((0.02, 0.05))
    assert not standing.lying


def test_ellipsoid_spec() -> None:
    spec = parse_object("ellipsoid:rx=0.03,ry=0.02,rz=0.01,mass=0.05")
    assert spec.shape == "ellipsoid"
    assert spec.size == pytest.approx((0.03, 0.02, 0.01))
    by_diameter = parse_object("ellipsoid:dx=0.06,dy=0.04,dz=0.02,mass_g=50")
    assert by_diameter.size == pytest.approx((0.03, 0.02, 0.01))
    assert by_diameter.mass_kg == pytest.approx(0.05)


def test_base_shape_mapping_builds_a_custom_object() -> None:
    spec = object_from_mapping({"shape": "sphere", "radius": 0.02, "mass_g": 10, "name": "pea"})
    assert spec == ObjectSpec("pea", "sphere", (0.02,), 0.01, description="custom sphere")


@pytest.mark.parametrize(
    "text",
    [
        "",
        "   ",
        "sphere:",
        "sphere:radius",
        "sphere:radius=",
        "sphere:=0.02",
        "sphere:color=red",  # unknown key
        "sphere:radius=abc,mass=0.1",  # non-number
        "sphere:radius=nan,mass=0.1",
        "sphere:radius=-0.1,mass=0.1",  # negative size
        "sphere:radius=0,mass=0.1",
        "sphere:radius=2,mass=0.1",  # huge size
        "sphere:radius=0.02,mass=-1",
        "sphere:radius=0.02,mass=1000",
        "sphere:radius=0.02,mass=0.1,mass_g=100",  # both masses
        "sphere:radius=0.02,mass=0.1,friction=1;2",  # friction needs 1 or 3 values
        "sphere:radius=0.02,mass=0.1,name=two words",
        "box",  # a base shape needs its size and mass
        "box:size=0.05",  # missing mass for a base shape
        "box:mass=0.05",  # missing size
        "box:sx=0.02,mass=0.05",
        "ellipsoid:rx=0.03,ry=0.02,rz=0.01",  # missing mass
        "ellipsoid:rx=0.03,ry=0.02,mass=0.05",  # missing an axis
        "cylinder:radius=0.02,mass=0.1,lying=maybe",
        "egg:radius=0.02",  # not a key of an ellipsoid
    ],
)
def test_malformed_specs(text: str) -> None:
    with pytest.raises(ObjectSpecError):
        parse_object(text)


@pytest.mark.parametrize(
    "values",
    [
        {"shape": "sphere", "radius": 0.02},  # missing mass for a base shape
        {"shape": "cylinder", "radius": 0.02, "mass": 0.1},  # missing length
        {"shape": "cylinder", "length": 0.1, "mass": 0.1},  # missing radius
        {"shape": "cone", "radius": 0.02, "mass": 0.1},  # unknown shape
        {"radius": 0.02, "mass": 0.1},  # no shape at all
    ],
)
def test_malformed_mappings(values: dict[str, object]) -> None:
    with pytest.raises(ObjectSpecError):
        object_from_mapping(values)


# ---------------------------------------------------------------------------- YAML files


def test_yaml_single_entry(tmp_path: Path) -> None:
    file = tmp_path / "ball.yaml"
    file.write_text("name: big-ball\nshape: sphere\nradius: 0.04\nmass_g: 80\n")
    (spec,) = load_objects(file)
    assert spec.name == "big-ball"
    assert spec.shape == "sphere"
    assert spec.size == (0.04,)
    assert spec.mass_kg == pytest.approx(0.08)
    assert resolve_object(str(file)) == spec


def test_yaml_several_entries(tmp_path: Path) -> None:
    file = tmp_path / "objects.yml"
    file.write_text(
        "- {name: brick, shape: box, sx: 0.1, sy: 0.05, sz: 0.03, size: 0.05, mass: 0.2}\n"
        "- {name: rod, shape: cylinder, radius: 0.01, length: 0.2, mass_g: 30, lying: true}\n"
        "- {name: heavy-egg, base: egg, mass_g: 90}\n"
        "- {name: grippy, shape: ellipsoid, rx: 0.03, ry: 0.02, rz: 0.02, mass: 0.05,\n"
        "   friction: [0.9, 0.01, 0.001]}\n"
    )
    brick, rod, egg, grippy = load_objects(file)
    assert brick.size == pytest.approx((0.05, 0.025, 0.015))
    assert rod.shape == "cylinder" and rod.lying
    assert rod.size == pytest.approx((0.01, 0.1))
    assert rod.mass_kg == pytest.approx(0.03)
    assert egg.name == "heavy-egg"
    assert egg.size == get_object("egg").size
    assert egg.mass_kg == pytest.approx(0.09)
    assert grippy.friction == (0.9, 0.01, 0.001)
    assert resolve_object(str(file)) == brick


@pytest.mark.parametrize(
    "content",
    [
        "name: [unclosed\n",  # not YAML
        "- just a string\n",  # entry not a mapping
        "shape: sphere\nradius: 0.02\n",  # missing mass
        "- {shape: sphere, radius: 0.02, mass: 0.1}\n- {shape: sphere, radius: x, mass: 1}\n",
        "shape: sphere\nradius: 0.02\nmass: 0.1\ncolour: red\n",
    ],
)
def test_bad_yaml_files(tmp_path: Path, content: str) -> None:
    file = tmp_path / "bad.yaml"
    file.write_text(content)
    with pytest.raises(ObjectSpecError, match=r"bad\.yaml"):
        load_objects(file)


def test_yaml_errors_name_the_entry(tmp_path: Path) -> None:
    file = tmp_path / "two.yaml"
    file.write_text("- {shape: sphere, radius: 0.02, mass: 0.1}\n- {shape: sphere, radius: 0.02}\n")
    with pytest.raises(ObjectSpecError, match="entry 1"):
        load_objects(file)


def test_yaml_unknown_base_and_missing_file(tmp_path: Path) -> None:
    file = tmp_path / "base.yaml"
    file.write_text("base: banana\nmass_g: 10\n")
    with pytest.raises(UnknownObjectError):
        load_objects(file)
    with pytest.raises(ObjectSpecError, match="does not exist"):
        load_objects(tmp_path / "missing.yaml")


def test_an_object_must_be_smaller_than_a_module() -> None:
    """The fit rule: the largest horizontal extent (a box's diagonal) below the pitch."""
    from mantagrid.errors import SceneError
    from mantagrid.layout import Layout
    from mantagrid.platform.base import check_fits

    cube = parse_object("box:size=0.1,mass=0.1")
    assert cube.extent_m == pytest.approx(0.1 * 2**0.5)  # the diagonal, at any yaw
    assert get_object("cylinder").extent_m == pytest.approx(2 * (0.065**2 + 0.015**2) ** 0.5)
    check_fits(cube, Layout(1, 1, pitch_m=0.15))
    with pytest.raises(SceneError, match=r"'box' is 0.141 m across.*side of 0.14 m"):
        check_fits(cube, Layout(1, 1, pitch_m=0.14))
    ball = parse_object("sphere:radius=0.25,mass=1")
    with pytest.raises(SceneError, match=r"0\.5 m across"):  # as wide as the module: refused
        check_fits(ball, Layout(2, 2))
    for spec in CATALOGUE.values():  # the paper's objects fit its 0.5 m modules
        check_fits(spec, Layout(2, 2))

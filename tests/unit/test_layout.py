"""Grid topology: counts, sharing, membership, geometry, parsing (mantagrid.layout)."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mantagrid.errors import GridSpecError, LayoutError, PointOutsideError
from mantagrid.layout import Layout, parse_grid

sides = st.integers(min_value=1, max_value=16)
pitches = st.floats(min_value=0.1, max_value=2.0, allow_nan=False, allow_infinity=False)
small_sides = st.integers(min_value=1, max_value=5)


@st.composite
def layouts(draw: st.DrawFn, side: st.SearchStrategy[int] = sides) -> Layout:
    return Layout(draw(side), draw(side), draw(pitches))


def _relation(layout: Layout, a: int, b: int) -> str:
    (ra, ca), (rb, cb) = layout.module_rc(a), layout.module_rc(b)
    dr, dc = abs(ra - rb), abs(ca - cb)
    if dr + dc == 1:
        return "edge"
    if dr == 1 and dc == 1:
        return "diagonal"
    return "none"


# ---------------------------------------------------------------------------- counts


@given(layouts())
def test_counts(layout: Layout) -> None:
    assert layout.n_actuators == (layout.rows + 1) * (layout.cols + 1)
    assert layout.n_modules == layout.rows * layout.cols
    assert layout.actuator_positions.shape == (layout.n_actuators, 2)
    assert layout.module_centers.shape == (layout.n_modules, 2)


@given(layouts())
def test_four_distinct_actuators_per_module(layout: Layout) -> None:
    for m in range(layout.n_modules):
        acts = layout.actuators_of(m)
        assert len(acts) == 4
        assert len(set(acts)) == 4
        assert all(0 <= a < layout.n_actuators for a in acts)


@given(layouts())
def test_actuators_of_are_the_corners_in_documented_order(layout: Layout) -> None:
    half = layout.pitch_m / 2
    for m in range(layout.n_modules):
        cx, cy = layout.module_center(m)
        expected = [(cx - half, cy + half), (cx + half, cy + half)]
        expected += [(cx - half, cy - half), (cx + half, cy - half)]
        for actuator, (ex, ey) in zip(layout.actuators_of(m), expected, strict=True):
            x, y = layout.actuator_xy(actuator)
            assert x == pytest.approx(ex, abs=1e-9)
            assert y == pytest.approx(ey, abs=1e-9)


# ---------------------------------------------------------------------------- sharing


@given(layouts(small_sides))
def test_sharing_by_set_intersection_all_pairs(layout: Layout) -> None:
    expected = {"edge": 2, "diagonal": 1, "none": 0}
    for a, b in itertools.combinations(range(layout.n_modules), 2):
        common = set(layout.actuators_of(a)) & set(layout.actuators_of(b))
        assert len(common) == expected[_relation(layout, a, b)], (a, b)
        assert set(layout.shared_actuators(a, b)) == common
        assert layout.shared_actuators(a, b) == layout.shared_actuators(b, a)


@given(layouts())
@settings(max_examples=50)
def test_sharing_via_neighbour_queries(layout: Layout) -> None:
    for m in range(layout.n_modules):
        for n in layout.edge_neighbours(m):
            assert _relation(layout, m, n) == "edge"
            assert len(layout.shared_actuators(m, n)) == 2
            assert layout.are_edge_adjacent(m, n)
            assert m in layout.edge_neighbours(n)
        for n in layout.diagonal_neighbours(m):
            assert _relation(layout, m, n) == "diagonal"
            assert len(layout.shared_actuators(m, n)) == 1
            assert not layout.are_edge_adjacent(m, n)
        assert layout.neighbours(m) == tuple(
            sorted(layout.edge_neighbours(m) + layout.diagonal_neighbours(m))
        )
        # every module that shares an actuator with m is one of its neighbours
        touching = {
            other
            for a in layout.actuators_of(m)
            for other in layout.modules_of_actuator(a)
            if other != m
        }
        assert touching == set(layout.neighbours(m))


@given(layouts())
def test_actuator_membership_by_position(layout: Layout) -> None:
    for a in range(layout.n_actuators):
        r, c = layout.actuator_rc(a)
        on_row_edge = r in (0, layout.rows)
        on_col_edge = c in (0, layout.cols)
        expected = 1 if on_row_edge and on_col_edge else 2 if on_row_edge or on_col_edge else 4
        modules = layout.modules_of_actuator(a)
        assert len(modules) == expected, a
        assert all(a in layout.actuators_of(m) for m in modules)


@given(layouts(small_sides))
def test_exclusive_union_shared_is_all(layout: Layout) -> None:
    for m in range(layout.n_modules):
        for n in layout.neighbours(m):
            exclusive = set(layout.exclusive_actuators(m, n))
            shared = set(layout.shared_actuators(m, n))
            assert exclusive | shared == set(layout.actuators_of(m))
            assert not exclusive & shared


def test_shared_actuators_rejects_same_module_and_bad_ids() -> None:
    layout = Layout(2, 2)
    with pytest.raises(LayoutError):
        layout.shared_actuators(1, 1)
    with pytest.raises(LayoutError):
        layout.actuators_of(4)
    with pytest.raises(LayoutError):
        layout.actuator_xy(9)
    with pytest.raises(LayoutError):
        layout.direction(0, 3)


# ---------------------------------------------------------------------------- geometry


@given(layouts())
def test_module_centre_maps_back(layout: Layout) -> None:
    for m in range(layout.n_modules):
        x, y = layout.module_center(m)
        assert layout.module_at(x, y) == m
        assert layout.module_of(x, y) == m
        assert layout.to_module_frame(m, x, y) == (0.0, 0.0)


@given(layouts(), st.floats(min_value=0.0, max_value=1.0))
def test_points_just_outside(layout: Layout, t: float) -> None:
    eps = 1e-6
    half_w, half_h = layout.width_m / 2, layout.height_m / 2
    x_along = -half_w + t * layout.width_m
    y_along = -half_h + t * layout.height_m
    outside = [
        (half_w + eps, y_along),
        (-half_w - eps, y_along),
        (x_along, half_h + eps),
        (x_along, -half_h - eps),
    ]
    for x, y in outside:
        assert layout.module_at(x, y) is None
        assert not layout.contains(x, y)
        with pytest.raises(PointOutsideError):
            layout.module_of(x, y)
    # and just inside is a module
    assert layout.module_at(half_w - eps, y_along) is not None
    assert layout.module_at(x_along, -half_h + eps) is not None


def test_non_finite_points_are_outside() -> None:
    layout = Layout(2, 2)
    assert layout.module_at(float("nan"), 0.0) is None
    assert layout.module_at(0.0, float("inf")) is None


@given(layouts())
@settings(max_examples=30)
def test_to_dict_shape(layout: Layout) -> None:
    d = layout.to_dict()
    assert set(d) == {"rows", "cols", "pitch_m", "actuators", "modules"}
    assert (d["rows"], d["cols"], d["pitch_m"]) == (layout.rows, layout.cols, layout.pitch_m)
    actuators = d["actuators"]
    modules = d["modules"]
    assert isinstance(actuators, list)
    assert isinstance(modules, list)
    assert len(actuators) == layout.n_actuators
    assert len(modules) == layout.n_modules
    for i, entry in enumerate(actuators):
        assert set(entry) == {"id", "x", "y"}
        assert entry["id"] == i
        assert (entry["x"], entry["y"]) == layout.actuator_xy(i)
    for i, entry in enumerate(modules):
        assert set(entry) == {"id", "actuators", "center"}
        assert entry["id"] == i
        assert entry["actuators"] == list(layout.actuators_of(i))
        assert entry["center"] == list(layout.module_center(i))


# ---------------------------------------------------------------------------- the paper's 2x2


def test_paper_2x2_numbering() -> None:
    layout = Layout(2, 2, pitch_m=0.5)
    assert layout.actuators_of(0) == (0, 1, 3, 4)
    assert layout.actuators_of(1) == (1, 2, 4, 5)
    assert layout.actuators_of(2) == (3, 4, 6, 7)
    assert layout.actuators_of(3) == (4, 5, 7, 8)
    assert layout.shared_actuators(0, 2) == (3, 4)
    assert layout.shared_actuators(0, 1) == (1, 4)
    assert layout.shared_actuators(0, 3) == (4,)
    assert layout.shared_actuators(1, 2) == (4,)
    assert layout.actuator_xy(0) == (-0.5, 0.5)
    assert layout.actuator_xy(4) == (0.0, 0.0)
    assert layout.actuator_xy(8) == (0.5, -0.5)
    assert layout.module_center(0) == (-0.25, 0.25)
    assert layout.module_center(3) == (0.25, -0.25)
    assert layout.modules_of_actuator(4) == (0, 1, 2, 3)
    assert layout.modules_of_actuator(0) == (0,)
    assert layout.modules_of_actuator(1) == (0, 1)
    assert layout.edge_neighbours(0) == (1, 2)
    assert layout.diagonal_neighbours(0) == (3,)
    assert layout.direction(0, 1) == (1, 0)
    assert layout.direction(0, 2) == (0, -1)
    assert layout.exclusive_actuators(0, 1) == (0, 3)


@pytest.mark.parametrize(
    ("x", "y", "module"),
    [
        # interior boundaries: x goes to the module on the right, y to the module above
        (0.0, 0.25, 1),
        (0.0, -0.25, 3),
        (-0.25, 0.0, 0),
        (0.25, 0.0, 1),
        (0.0, 0.0, 1),
        # the outermost edges belong to the module beside them
        (-0.5, 0.25, 0),
        (0.5, 0.25, 1),
        (-0.25, 0.5, 0),
        (-0.25, -0.5, 2),
        (0.5, -0.5, 3),
        (-0.5, 0.5, 0),
        (-0.5, -0.5, 2),
        (0.5, 0.5, 1),
        (0.0, -0.5, 3),
        (-0.5, 0.0, 0),
    ],
)
def test_boundary_rule_2x2(x: float, y: float, module: int) -> None:
    assert Layout(2, 2, pitch_m=0.5).module_at(x, y) == module


def test_boundary_rule_columns_with_rounding() -> None:
    layout = Layout(16, 16, pitch_m=0.1)  # e.g. x = -0.7000000000000001 goes to column 0
    for r in range(layout.rows):
        for c in range(1, layout.cols):
            x, _ = layout.actuator_xy(layout.actuator_id(r, c))
            _, y = layout.module_center(layout.module_id(r, c))
            assert layout.module_at(x, y) == layout.module_id(r, c), (r, c)


@given(layouts())
@settings(max_examples=50)
def test_boundary_rule_rows_on_random_grids(layout: Layout) -> None:
    for r in range(1, layout.rows):
        for c in range(layout.cols):
            _, y = layout.actuator_xy(layout.actuator_id(r, c))
            x, _ = layout.module_center(layout.module_id(r, c))
            assert layout.module_at(x, y) == layout.module_id(r - 1, c)


# ---------------------------------------------------------------------------- parsing


@pytest.mark.parametrize(
    ("text", "expected"),
    [("2x2", (2, 2)), ("3X4", (3, 4)), (" 1x16 ", (1, 16)), ("64x64", (64, 64))],
)
def test_parse_grid_good(text: str, expected: tuple[int, int]) -> None:
    assert parse_grid(text) == expected
    assert Layout.from_grid(text).grid == f"{expected[0]}x{expected[1]}"


@pytest.mark.parametrize(
    "text", ["", "2", "0x3", "3x0", "2x", "x2", "axb", "65x1", "1x65", "2x2x2", "-1x2", "2.5x2"]
)
def test_parse_grid_bad(text: str) -> None:
    with pytest.raises(GridSpecError):
        parse_grid(text)


@pytest.mark.parametrize(
    ("rows", "cols", "pitch"),
    [(0, 2, 0.5), (2, 65, 0.5), (2, 2, 0.0), (2, 2, float("nan")), (2, 2, 10.0)],
)
def test_layout_rejects_bad_values(rows: int, cols: int, pitch: float) -> None:
    with pytest.raises(GridSpecError):
        Layout(rows, cols, pitch)

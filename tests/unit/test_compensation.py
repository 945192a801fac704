"""Compensation strategies for shared-actuator interference (mantagrid.control.compensation)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mantagrid.control.compensation import (
    STRATEGIES,
    Compensation,
    Level,
    bounded_lstsq,
    compensated_commands,
    free_actuators,
    get_strategy,
    grow_rings,
    mirror_actuator,
    module_plane,
    neighbour_ring,
)
from mantagrid.control.passing import passing_commands
from mantagrid.errors import ConfigError, ControlError
from mantagrid.layout import Layout

L2 = Layout(2, 2)
H = 0.05


def all_strategies() -> list[Compensation]:
    return [
        *STRATEGIES.values(),
        get_strategy("level", rings=2),
        get_strategy("level", rings=2, contain=True),
        get_strategy("stabilise", height_m=0.3),
    ]


# --------------------------------------------------------------------- an independent plane fit
def lsq_plane(layout: Layout, module: int, heights: dict[int, float]) -> np.ndarray:
    """(mean, rise to +x edge, rise to +y edge) by numpy least squares on the corner xy."""
    corners = layout.actuators_of(module)
    cx, cy = layout.module_center(module)
    half = layout.pitch_m / 2
    design = []
    z = []
    for a in corners:
        x, y = layout.actuator_xy(a)
        design.append([1.0, (x - cx) / half, (y - cy) / half])
        z.append(heights.get(a, 0.0))
    coef, *_ = np.linalg.lstsq(np.array(design), np.array(z), rcond=None)
    return np.asarray(coef, dtype=float)


def level_objective(
    layout: Layout,
    modules: list[int],
    heights: dict[int, float],
    reference: dict[int, float],
    offset_weight: float,
) -> float:
    total = 0.0
    for m in modules:
        d = lsq_plane(layout, m, heights) - lsq_plane(layout, m, reference)
        total += offset_weight * d[0] ** 2 + d[1] ** 2 + d[2] ** 2
    return total


def test_module_plane_matches_an_independent_least_squares_fit() -> None:
    rng = np.random.default_rng(3)
    layout = Layout(3, 4, pitch_m=0.4)
    heights = {a: float(rng.uniform(-0.2, 0.2)) for a in range(layout.n_actuators)}
    for m in range(layout.n_modules):
        plane = module_plane(layout, m, heights)
        expected = lsq_plane(layout, m, heights)
        assert np.allclose([plane.offset_m, plane.rise_x_m, plane.rise_y_m], expected, atol=1e-12)
        sx, sy = plane.slope(layout.pitch_m)
        assert math.isclose(sx, expected[1] / 0.2, abs_tol=1e-12)
        assert math.isclose(sy, expected[2] / 0.2, abs_tol=1e-12)


# --------------------------------------------------------------------- the contract, randomised
@st.composite
def problems(draw: st.DrawFn) -> tuple[Layout, list[int], dict[int, float], dict[int, float]]:
    rows = draw(st.integers(1, 6))
    cols = draw(st.integers(1, 6))
    layout = Layout(rows, cols)
    active = draw(
        st.lists(st.integers(0, layout.n_modules - 1), min_size=1, max_size=4, unique=True)
    )
    held = sorted({a for m in active for a in layout.actuators_of(m)})
    commanded = draw(st.lists(st.sampled_from(held), unique=True, max_size=len(held)))
    value = st.floats(-0.35, 0.35, allow_nan=False)
    commands = {a: draw(value) for a in commanded}
    reference = {
        a: draw(value)
        for a in draw(st.lists(st.integers(0, layout.n_actuators - 1), unique=True, max_size=8))
    }
    return layout, active, commands, reference


@settings(max_examples=150, deadline=None)
@given(
    problem=problems(),
    index=st.integers(0, len(all_strategies()) - 1),
    low=st.floats(-0.3, -0.02),
    high=st.floats(0.02, 0.3),
    restrict=st.booleans(),
)
def test_every_strategy_leaves_active_commands_alone_and_respects_the_stroke(
    problem: tuple[Layout, list[int], dict[int, float], dict[int, float]],
    index: int,
    low: float,
    high: float,
    restrict: bool,
) -> None:
    layout, active, commands, reference = problem
    strategy = all_strategies()[index]
    ring = neighbour_ring(layout, active)
    passive = ring[:1] if restrict else None
    out = strategy.compensate(
        layout, active, commands, passive=passive, reference=reference, stroke_m=(low, high)
    )
    held = {a for m in active for a in layout.actuators_of(m)}
    assert not set(out) & held
    assert not set(out) & set(commands)
    for height in out.values():
        assert low <= height <= high and math.isfinite(height)
    # only actuators of the protected modules (and, for level, the further rings) move
    rings = strategy.rings if isinstance(strategy, Level) else 1
    protected = grow_rings(layout, active, ring if passive is None else passive, rings)
    assert set(out) <= set(free_actuators(layout, active, protected, commands))
    merged = compensated_commands(
        strategy,
        layout,
        active,
        commands,
        passive=passive,
        reference=reference,
        stroke_m=(low, high),
    )
    for actuator, height in commands.items():
        assert merged[actuator] == height  # untouched, even outside the stroke


def test_no_active_module_means_no_compensation() -> None:
    for strategy in all_strategies():
        assert strategy.compensate(L2, [], {}) == {}


# --------------------------------------------------------------------- the paper's 2x2 cases
def test_none_keeps_the_free_actuators_level() -> None:
    out = STRATEGIES["none"].compensate(L2, [0], {0: 0.1, 1: -0.1, 3: 0.1, 4: -0.1})
    assert out == {2: 0.0, 5: 0.0, 6: 0.0, 7: 0.0, 8: 0.0}


def test_stabilise_raises_the_passive_modules_non_shared_actuators() -> None:
    # the paper: 0.35 m on a 0-0.4 m stroke whose middle is 0.2 m -> +0.15 m on ours
    pid = {0: 0.02, 1: -0.01, 3: 0.03, 4: -0.02}
    out = STRATEGIES["stabilise"].compensate(L2, [0], pid, passive=[2])
    assert out.keys() == {6, 7}
    assert all(math.isclose(v, 0.15, abs_tol=1e-12) for v in out.values())
    # diagonal: the three actuators of M3 not shared with M0
    out = STRATEGIES["stabilise"].compensate(L2, [0], pid, passive=[3])
    assert out.keys() == {5, 7, 8}
    # the height is a parameter, clipped to the stroke
    out = get_strategy("stabilise", height_m=0.5).compensate(L2, [0], pid, passive=[2])
    assert out == {6: 0.2, 7: 0.2}


def test_mirror_copies_the_passing_action_across_the_shared_edge() -> None:
    commands = passing_commands(L2, 0, 1, H)  # raise A0, A3; lower A1, A2, A4, A5
    active_cmds = {a: float(commands[a]) for a in (0, 1, 2, 3, 4, 5)}
    out = STRATEGIES["mirror"].compensate(L2, [0, 1], active_cmds, passive=[2])
    # A6 mirrors A0 across the A3-A4 edge, A7 mirrors A1
    assert out == pytest.approx({6: H, 7: -H}, abs=1e-12)
    # both passive modules: A7 is A1's image for M2 and for M3 (image of A1 across A4-A5)
    out = STRATEGIES["mirror"].compensate(L2, [0, 1], active_cmds)
    assert out == pytest.approx({6: H, 7: -H, 8: -H}, abs=1e-12)


def test_mirror_images() -> None:
    assert mirror_actuator(L2, 6, 2, 0) == 0  # across the horizontal edge A3-A4
    assert mirror_actuator(L2, 7, 2, 0) == 1
    assert mirror_actuator(L2, 5, 1, 0) == 3  # across the vertical edge A1-A4
    assert mirror_actuator(L2, 8, 3, 0) == 0  # through the shared corner A4
    assert mirror_actuator(L2, 5, 3, 0) == 3
    assert mirror_actuator(Layout(1, 3), 3, 2, 0) is None  # nothing shared


def test_full_and_half_mirror_take_the_passing_height() -> None:
    # opposite passing: M0's trailing edge A3, A4 (shared with M2) rises by h_raise
    cmds = {0: -H, 1: -H, 3: H, 4: H}
    full = STRATEGIES["full-mirror"].compensate(L2, [0], cmds, passive=[2])
    half = STRATEGIES["half-mirror"].compensate(L2, [0], cmds, passive=[2])
    assert full == pytest.approx({6: H, 7: H}, abs=1e-12)
    assert half == pytest.approx({6: H / 2, 7: H / 2}, abs=1e-12)


# --------------------------------------------------------------------- level on a rigid plane
def test_level_reproduces_a_reachable_plane_exactly() -> None:
    rng = np.random.default_rng(7)
    for _ in range(60):
        layout = Layout(int(rng.integers(1, 5)), int(rng.integers(1, 5)))
        if layout.n_modules < 2:
            continue
        truth = {a: float(rng.uniform(-0.1, 0.1)) for a in range(layout.n_actuators)}
        k = int(rng.integers(1, max(2, layout.n_modules // 2)))
        active = [int(m) for m in rng.choice(layout.n_modules, size=k, replace=False)]
        held = {a for m in active for a in layout.actuators_of(m)}
        commands = {a: truth[a] for a in held}
        for strategy in (Level(), Level(rings=2), Level(offset_weight=1.0)):
            out = strategy.compensate(layout, active, commands, reference=truth)
            heights = {**commands, **out}
            protected = grow_rings(layout, active, neighbour_ring(layout, active), strategy.rings)
            for m in protected:
                assert np.allclose(
                    lsq_plane(layout, m, heights), lsq_plane(layout, m, truth), atol=1e-9
                ), (layout, active, m)


def test_level_on_a_diagonal_neighbour_is_the_exact_saddle() -> None:
    # one shared actuator (A4) at s: three free ones keep M3's plane level exactly
    for s in (0.05, -0.12, 0.2):
        out = STRATEGIES["level"].compensate(L2, [0], {0: 0.0, 1: 0.0, 3: 0.0, 4: s}, passive=[3])
        assert out == pytest.approx({5: -s, 7: -s, 8: s}, abs=1e-9)
        assert np.allclose(lsq_plane(L2, 3, {4: s, **out}), 0.0, atol=1e-9)


def test_level_with_both_shared_raised_lifts_the_free_side() -> None:
    cmds = {0: -H, 1: -H, 3: H, 4: H}
    for w in (0.0, 0.01, 0.5):
        out = get_strategy("level", offset_weight=w).compensate(L2, [0], cmds, passive=[2])
        expected = H * (1 - w) / (1 + w)
        assert out == pytest.approx({6: expected, 7: expected}, abs=1e-9)


def test_level_when_the_stroke_makes_the_plane_unreachable() -> None:
    # reference: M2 tilted up towards its bottom edge; now A3, A4 are at the top of the stroke,
    # so keeping the tilt needs A6 = A7 = 0.3 m, beyond the 0.2 m stroke
    reference = {3: 0.0, 4: 0.0, 6: 0.1, 7: 0.1}
    cmds = {0: 0.0, 1: 0.0, 3: 0.2, 4: 0.2}
    strategy = Level(offset_weight=0.01)
    out = strategy.compensate(L2, [0], cmds, passive=[2], reference=reference)
    assert out == pytest.approx({6: 0.2, 7: 0.2}, abs=1e-9)  # the best is at the bound

    def objective(h6: float, h7: float) -> float:
        heights = {**cmds, 6: h6, 7: h7}
        return level_objective(L2, [2], heights, reference, 0.01)

    best = objective(out[6], out[7])
    grid = np.linspace(-0.2, 0.2, 81)
    assert best <= min(objective(a, b) for a, b in itertools.product(grid, grid)) + 1e-12


def test_level_solves_shared_free_actuators_jointly() -> None:
    # perpendicular passing: A7 is free and shared by M2 and M3, which want opposite values
    commands = passing_commands(L2, 0, 1, H)
    cmds = {a: float(commands[a]) for a in (0, 1, 2, 3, 4, 5)}
    out = STRATEGIES["level"].compensate(L2, [0, 1], cmds)
    assert out.keys() == {6, 7, 8}

    def objective(x: np.ndarray) -> float:
        heights = {**cmds, 6: float(x[0]), 7: float(x[1]), 8: float(x[2])}
        return level_objective(L2, [2, 3], heights, {}, 0.01)

    best = objective(np.array([out[6], out[7], out[8]]))
    rng = np.random.default_rng(0)
    x0 = np.array([out[6], out[7], out[8]])
    for _ in range(300):  # no nearby feasible point is better
        trial = np.clip(x0 + rng.normal(0, 0.02, 3), -0.2, 0.2)
        assert best <= objective(trial) + 1e-12


def test_level_rings_two_contains_the_disturbance_one_module_further() -> None:
    row = Layout(1, 4)  # actuators A0-A4 on top, A5-A9 below; M0 = {A0, A1, A5, A6}
    cmds = {0: 0.0, 5: 0.0, 1: 0.1, 6: 0.1}  # M0's edge shared with M1 raised
    one = get_strategy("level", offset_weight=0.0).compensate(row, [0], cmds)
    two = get_strategy("level", offset_weight=0.0, rings=2).compensate(row, [0], cmds)
    assert one.keys() == {2, 7}
    assert two.keys() == {2, 3, 7, 8}
    h1, h2 = {**cmds, **one}, {**cmds, **two}
    assert np.allclose(lsq_plane(row, 1, h1)[1:], 0.0, atol=1e-9)
    assert not np.allclose(lsq_plane(row, 2, h1)[1:], 0.0, atol=1e-3)  # passed on to M2
    for m in (1, 2):
        assert np.allclose(lsq_plane(row, m, h2)[1:], 0.0, atol=1e-9)


def test_level_contain_holds_the_outer_boundary_and_spreads_the_step() -> None:
    row = Layout(1, 4)
    cmds = {0: 0.0, 5: 0.0, 1: 0.1, 6: 0.1}
    strategy = get_strategy("level", offset_weight=0.0, rings=2, contain=True)
    out = strategy.compensate(row, [0], cmds)
    # A3, A8 (shared with M3, outside the two rings) stay at the reference; A2, A7 take
    # half the step, so M1 and M2 each tilt by half of what M1 alone would without
    assert out == pytest.approx({2: 0.05, 7: 0.05, 3: 0.0, 8: 0.0}, abs=1e-9)
    heights = {**cmds, **out}
    assert np.allclose(lsq_plane(row, 3, heights), 0.0, atol=1e-12)
    none = {**cmds, 2: 0.0, 7: 0.0}
    tilt_none = abs(lsq_plane(row, 1, none)[1])
    for m in (1, 2):
        assert math.isclose(abs(lsq_plane(row, m, heights)[1]), tilt_none / 2, abs_tol=1e-9)
    # with a reference, the boundary is held at the reference heights
    ref = {3: 0.02, 8: -0.01}
    out = strategy.compensate(row, [0], cmds, reference=ref)
    assert out[3] == pytest.approx(0.02) and out[8] == pytest.approx(-0.01)


def test_level_weights_occupied_modules_above_empty_ones() -> None:
    cmds = {0: -H, 1: -H, 3: H, 4: H}
    plain = STRATEGIES["level"].compensate(L2, [0], cmds)
    weighted = STRATEGIES["level"].compensate(L2, [0], cmds, occupied=[2])

    def tilt(out: dict[int, float]) -> float:
        return float(np.hypot(*lsq_plane(L2, 2, {**cmds, **out})[1:]))

    assert tilt(weighted) < tilt(plain)


# --------------------------------------------------------------------- the solver
@settings(max_examples=100, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    m=st.integers(1, 4),
)
def test_bounded_lstsq_is_the_box_minimiser(seed: int, m: int) -> None:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(m, 2))
    b = rng.normal(size=m)
    lo, hi = np.array([-0.5, -0.3]), np.array([0.4, 0.6])
    x = bounded_lstsq(a, b, lo, hi, ridge=1e-9)
    assert np.all(x >= lo) and np.all(x <= hi)

    def f(v: np.ndarray) -> float:
        return float(np.sum((a @ v - b) ** 2))

    grid = [
        np.array(p)
        for p in itertools.product(np.linspace(-0.5, 0.4, 46), np.linspace(-0.3, 0.6, 46))
    ]
    assert f(x) <= min(f(p) for p in grid) + 1e-9


def test_bounded_lstsq_unconstrained_solution_when_inside() -> None:
    a = np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]])
    x_true = np.array([0.1, -0.05])
    x = bounded_lstsq(a, a @ x_true, np.full(2, -1.0), np.full(2, 1.0))
    assert np.allclose(x, x_true, atol=1e-10)


def test_bounded_lstsq_rejects_bad_input() -> None:
    with pytest.raises(ControlError):
        bounded_lstsq(np.ones((2, 2)), np.ones(3), np.zeros(2), np.ones(2))
    with pytest.raises(ControlError):
        bounded_lstsq(np.ones((2, 2)), np.ones(2), np.ones(2), np.zeros(2))


# --------------------------------------------------------------------- registry and errors
def test_registry_and_parameters() -> None:
    assert set(STRATEGIES) == {"none", "stabilise", "mirror", "full-mirror", "half-mirror", "level"}
    # describe() goes into a run folder's config: it names the strategy and every parameter
    # that shapes its answer, so that the strategy can be rebuilt from it exactly (each
    # parameter of each strategy is away from its default in one of these)
    changed = [
        *all_strategies(),
        get_strategy("full-mirror", fraction=0.8),
        get_strategy("half-mirror", fraction=0.3),
        get_strategy("level", offset_weight=0.5, empty_weight=0.3, ridge=1e-5),
    ]
    for strategy in changed:
        described = strategy.describe()
        rebuilt = get_strategy(described.pop("strategy"), **described)
        assert rebuilt == strategy, strategy
    with pytest.raises(ConfigError, match="unknown compensation strategy"):
        get_strategy("magic")
    with pytest.raises(ConfigError, match="no parameter"):
        get_strategy("none", height_m=0.1)
    with pytest.raises(ConfigError):
        get_strategy("level", rings=0)
    with pytest.raises(ConfigError):
        get_strategy("stabilise", height_m=float("nan"))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"active": [9], "commands": {}}, "no module"),
        ({"active": [0], "commands": {42: 0.0}}, "no actuator"),
        ({"active": [0], "commands": {0: float("nan")}}, "finite"),
        ({"active": [0], "commands": {}, "passive": [0]}, "both active and passive"),
        ({"active": [0], "commands": {}, "stroke_m": (0.2, -0.2)}, "stroke"),
    ],
)
def test_bad_inputs_raise_control_errors(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ControlError, match=match):
        STRATEGIES["level"].compensate(L2, **kwargs)  # type: ignore[arg-type]

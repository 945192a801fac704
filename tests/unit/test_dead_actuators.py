"""Dead actuators from first principles: which passes they rule out, the routes around them,
the plane fitted through a dead corner, and a platform that holds a dead actuator still."""

from __future__ import annotations

import itertools
import math
from collections import deque

import numpy as np
import pytest

from mantagrid.control.passing import actuators_to_raise
from mantagrid.control.position import PositionController, PositionGains, plane_normal
from mantagrid.dead_actuators import DeadActuators, parse_actuators
from mantagrid.errors import ConfigError, ControlError, RouteBlockedError
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.planning.routes import AvoidingRouter, ManhattanRouter
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.mock import MockPlatform

GRID = Layout.from_grid("3x3")


def test_actuators_parse_with_or_without_the_a_and_bad_ones_are_refused() -> None:
    assert parse_actuators("A4,A11", GRID) == (4, 11)
    assert parse_actuators(" 4, a11 ,4", GRID) == (4, 11)
    for bad, needle in (("A16", "does not exist"), ("B4", "bad actuator"), (" , ", "no actuator")):
        with pytest.raises(ConfigError, match=needle):
            parse_actuators(bad, GRID)


@pytest.mark.parametrize("dead", range(GRID.n_actuators))
def test_a_pass_is_ruled_out_exactly_when_it_would_move_the_dead_actuator(dead: int) -> None:
    faults = DeadActuators.at_rest(GRID, [dead])
    for src in range(GRID.n_modules):
        for dst in GRID.edge_neighbours(src):
            for direction in ("center", "left", "right"):
                acts = actuators_to_raise(GRID, src, dst, direction)  # type: ignore[arg-type]
                moved = {*acts.raised, *acts.lowered}
                assert faults.can_pass(src, dst, direction) == (dead not in moved)
            # a centre pass moves all six actuators of the two modules
            both = set(GRID.actuators_of(src)) | set(GRID.actuators_of(dst))
            assert faults.can_pass(src, dst) == (dead not in both)


def test_with_nothing_dead_the_avoiding_router_is_the_manhattan_router() -> None:
    avoiding, manhattan = AvoidingRouter(DeadActuators(GRID)), ManhattanRouter()
    for start, target in itertools.product(range(GRID.n_modules), repeat=2):
        assert avoiding.route(GRID, start, target) == manhattan.route(GRID, start, target)


def _shortest_allowed(faults: DeadActuators, start: int, target: int) -> int | None:
    """Hops of the shortest allowed route, by a breadth-first search of its own."""
    hops = {start: 0}
    queue = deque([start])
    while queue:
        module = queue.popleft()
        for nxt in GRID.edge_neighbours(module):
            if nxt not in hops and faults.can_pass(module, nxt):
                hops[nxt] = hops[module] + 1
                queue.append(nxt)
    return hops.get(target)


@pytest.mark.parametrize("dead", [(5,), (6,), (0,), (5, 10), (1, 14)])
def test_routes_use_only_allowed_passes_and_are_shortest(dead: tuple[int, ...]) -> None:
    faults = DeadActuators.at_rest(GRID, dead)
    router = AvoidingRouter(faults)
    for start, target in itertools.product(range(GRID.n_modules), repeat=2):
        expected = _shortest_allowed(faults, start, target)
        if expected is None:
            with pytest.raises(RouteBlockedError, match=r"A\d+"):
                router.route(GRID, start, target)
            continue
        route = router.route(GRID, start, target)
        assert route[0] == start and route[-1] == target
        assert len(route) - 1 == expected
        for src, dst in itertools.pairwise(route):
            assert GRID.are_edge_adjacent(src, dst) and faults.can_pass(src, dst)


def test_a_dead_shared_actuator_sends_the_route_round_the_other_way() -> None:
    faults = DeadActuators.at_rest(GRID, [5])  # the corner of M0, M1, M3, M4
    assert ManhattanRouter().route(GRID, 2, 6) == [2, 1, 0, 3, 6]
    assert AvoidingRouter(faults).route(GRID, 2, 6) == [2, 5, 8, 7, 6]
    with pytest.raises(RouteBlockedError, match="A5"):
        AvoidingRouter(faults).route(GRID, 2, 4)


def _controller(stuck: dict[int, float]) -> PositionController:
    gains = PositionGains(dither_m=0.0)
    return PositionController(GRID, 4, gains, stroke_m=(-1.0, 1.0), stuck_m=stuck)


@pytest.mark.parametrize("corner", [5, 6, 9, 10])
@pytest.mark.parametrize("stuck", [0.0, 0.07, -0.12])
def test_the_plane_through_a_dead_corner_is_exact(corner: int, stuck: float) -> None:
    """The four commands lie on one plane of the commanded normal, through the stuck corner."""
    controller = _controller({corner: stuck})
    for theta_zx, theta_zy in ((0.1, -0.05), (-0.2, 0.15), (0.0, 0.0)):
        commands = controller.plane_commands(theta_zx, theta_zy)
        n_x, n_y, n_z = plane_normal(theta_zx, theta_zy)
        xy = controller.corners_xy
        # command = c + (n_x x + n_y y) / n_z for one constant c: the plane's slopes
        offsets = commands - (n_x * xy[:, 0] + n_y * xy[:, 1]) / n_z
        assert np.allclose(offsets, offsets[0], atol=1e-12)
        assert commands[controller.actuators.index(corner)] == pytest.approx(stuck, abs=1e-12)
    # with no dead corner it is the paper's plane through z0 (eq. 3): offsets zero
    free = _controller({}).plane_commands(0.1, -0.05)
    n_x, n_y, n_z = plane_normal(0.1, -0.05)
    assert np.allclose(free, (n_x * xy[:, 0] + n_y * xy[:, 1]) / n_z)


def test_two_dead_corners_leave_the_module_unpositionable() -> None:
    with pytest.raises(ControlError, match="A5, A6"):
        _controller({5: 0.0, 6: 0.0})
    faults = DeadActuators.at_rest(GRID, [5, 6])
    assert not faults.can_position(4) and faults.can_position(8)
    assert faults.corners(1) == (5, 6)


def test_a_dead_actuator_holds_its_height_whatever_is_commanded() -> None:
    layout = Layout.from_grid("2x2")
    with MockPlatform(layout) as platform:
        platform.reset(Scene((PlacedObject(get_object("sphere"), *layout.module_center(0)),)))
        platform.apply(np.full(layout.n_actuators, 0.05))
        platform.mark_dead([4])  # stuck where it was last commanded
        assert platform.dead_actuators.stuck_m == {4: 0.05}
        for _ in range(5):
            obs = platform.apply(np.full(layout.n_actuators, -0.1))
        assert obs.applied_commands[4] == pytest.approx(0.05)
        assert obs.actuator_heights[4] == pytest.approx(0.05, abs=1e-3)
        others = np.delete(obs.actuator_heights, 4)
        assert np.all(others < -0.05)  # the live ones follow
        assert not [e for e in obs.events if e.kind == "command_clamped"]
        assert platform.describe()["dead_actuators"] == {"A4": 0.05}
        assert math.isfinite(obs.time_s)


def test_the_multi_object_planner_never_uses_a_pass_that_moves_a_dead_actuator() -> None:
    from mantagrid.planning import PlanTask, plan

    faults = DeadActuators.at_rest(GRID, [5])
    # along the corridor M2 M5 M8 M7 M6 that A5 leaves, one behind the other
    tasks = [PlanTask("a", 5, 6), PlanTask("b", 2, 8)]
    result = plan(GRID, tasks, dead=faults)
    for path in result.paths.values():
        for src, dst in itertools.pairwise(path):
            assert src == dst or faults.can_pass(src, dst)
        assert not {0, 1, 3, 4} & set(path)
    with pytest.raises(RouteBlockedError, match=r"'a'.*A5"):
        plan(GRID, [PlanTask("a", 2, 4)], dead=faults)
    free = plan(GRID, tasks)  # with every actuator alive, a's shortest path is through M4
    assert {0, 1, 3, 4} & set(free.paths["a"])

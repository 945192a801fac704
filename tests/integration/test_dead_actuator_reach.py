"""A reach task on a 3x3 surface platform with a dead shared actuator: the route goes round
the modules it can no longer pass through and the object still arrives; a target those
modules hold ends at once with the outcome naming the actuator."""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco")

from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import Platform
from mantagrid.platform.registry import create_platform
from mantagrid.runtime.reach import ReachConfig, ReachTask, run_reach
from mantagrid.runtime.tuning import platform_reach_config

pytestmark = pytest.mark.sim

LAYOUT = Layout.from_grid("3x3")
BLOCKED = {0, 1, 3, 4}
"""The modules A5 is a corner of: no pass into or out of them moves only live actuators."""


def _closed_loop(platform: Platform) -> ReachConfig:
    """Closed loop with the platform's tuning (the draped sheet's, the surface's over it)."""
    return platform_reach_config(platform, mode="closed-loop")


def test_a_reach_routes_round_a_dead_shared_actuator_and_arrives() -> None:
    target = (-0.45, -0.45)  # in M6; the Manhattan route M2 M1 M0 M3 M6 needs A5
    with create_platform("surface", LAYOUT, {"dead_actuators": "A5"}) as platform:
        task = ReachTask(get_object("sphere"), LAYOUT.module_center(2), target)
        result = run_reach(platform, task, _closed_loop(platform))
        assert platform.actuator_heights()[5] == pytest.approx(0.0, abs=1e-9)
    assert result.success, (result.outcome, result.reason)
    assert result.modules_visited == [2, 5, 8, 7, 6]
    assert not BLOCKED & set(result.modules_visited)
    assert result.final_error_m is not None and result.final_error_m < 0.03


def test_a_target_behind_the_dead_actuator_ends_at_once_naming_it() -> None:
    with create_platform("surface", LAYOUT, {"dead_actuators": [5]}) as platform:
        task = ReachTask(get_object("sphere"), LAYOUT.module_center(2), (0.05, 0.05))  # M4
        result = run_reach(platform, task, _closed_loop(platform))
    assert not result.success and result.outcome == "actuator_dead"
    assert "A5" in result.reason and "M4" in result.reason
    assert result.transfers == 0 and result.time_s < 0.5


def test_a_module_with_two_dead_corners_cannot_position() -> None:
    with create_platform("surface", LAYOUT, {"dead_actuators": "A6,A7"}) as platform:
        task = ReachTask(get_object("sphere"), LAYOUT.module_center(2), (0.5, 0.4))  # M2 itself
        result = run_reach(platform, task, _closed_loop(platform))
    assert result.outcome == "actuator_dead"
    assert "A6, A7" in result.reason and "M2" in result.reason


def test_two_objects_in_parallel_keep_to_the_corridor_a_dead_actuator_leaves() -> None:
    from mantagrid.objects import with_name
    from mantagrid.runtime.parallel import ObjectTask, run_parallel

    sphere = get_object("sphere")
    tasks = [
        ObjectTask(with_name(sphere, "a"), LAYOUT.module_center(5), LAYOUT.module_center(6)),
        ObjectTask(with_name(sphere, "b"), LAYOUT.module_center(2), LAYOUT.module_center(8)),
    ]
    with create_platform("surface", LAYOUT, {"dead_actuators": "A5"}) as platform:
        result = run_parallel(platform, tasks, _closed_loop(platform))
    for name, one in result.results.items():
        assert one.success, (name, one.outcome, one.reason)
        assert not BLOCKED & set(one.modules_visited), (name, one.modules_visited)
    assert all(not BLOCKED & set(p) for plan in result.plans for p in plan.paths.values())


def test_an_actuator_that_dies_mid_run_sends_the_object_round_it() -> None:
    """A4 (a corner of M0 and M3 only) dies while the sphere is still in M2: the planned
    route M2 M1 M0 M3 M6 is given up for M2 M5 M8 M7 M6, and the sphere arrives."""
    with create_platform("surface", LAYOUT) as platform:
        killed: list[float] = []

        class KillA4:
            """A loop recorder that marks A4 dead after the first step."""

            def record_step(self, step: object) -> None:
                if not killed:
                    killed.append(platform.mark_dead([4]).stuck_m[4])

            def record_event(self, event: object, source: str | None) -> None:
                return None

        task = ReachTask(get_object("sphere"), LAYOUT.module_center(2), (-0.45, -0.45))
        result = run_reach(
            platform,
            task,
            _closed_loop(platform),
            recorders=[KillA4()],
        )
    assert killed == [0.0]
    assert result.success, (result.outcome, result.reason)
    assert result.modules_visited[0] == 2 and result.modules_visited[-1] == 6
    assert not {0, 3} & set(result.modules_visited), result.modules_visited

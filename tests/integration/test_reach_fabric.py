"""Reach tasks on the simulated 2x2 fabric: the executor end to end on the default (draped)
sheet with its control tuning, and its failures."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("mujoco")

from mantagrid.control.passing import PassingSchedule, RetryPolicy
from mantagrid.layout import Layout
from mantagrid.objects import get_object, parse_object, with_name
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig
from mantagrid.platform.tracking import TrackerConfig
from mantagrid.runtime.reach import CentringConfig, ReachConfig, ReachTask, run_reach
from mantagrid.runtime.tuning import platform_sheet, tuned_reach_config

pytestmark = pytest.mark.sim

LAYOUT = Layout(2, 2)
TARGET_IN_M3 = (0.2, -0.3)


# The puck on the draped sheet is left out: it cannot be held this far off a module's
# centre there (it times out 5-7 cm away; docs/fabric.md), so it runs on the taut sheet.
@pytest.mark.parametrize(
    ("name", "mode", "sheet"),
    [
        ("sphere", "closed-loop", "draped"),
        ("sphere", "timed", "draped"),
        ("puck", "closed-loop", "taut"),
    ],
)
def test_object_reaches_a_target_in_another_module(name: str, mode: str, sheet: str) -> None:
    task = ReachTask(get_object(name), LAYOUT.module_center(0), TARGET_IN_M3)
    with FabricPlatform(LAYOUT, FabricPlatformConfig.for_sheet(sheet)) as platform:
        assert platform_sheet(platform) == sheet
        config = tuned_reach_config(platform_sheet(platform), mode=mode)
        result = run_reach(platform, task, config)
        final = platform.true_positions()[name]
    assert result.success, result
    assert result.outcome == "reached"
    assert result.modules_visited[0] == 0 and result.modules_visited[-1] == 3
    assert result.transfers >= 1
    # the true (simulated) position agrees: within the threshold of the target
    assert math.hypot(final[0] - TARGET_IN_M3[0], final[1] - TARGET_IN_M3[1]) < 0.03


def test_a_pass_that_cannot_succeed_ends_after_the_bounded_retries() -> None:
    """A box with friction 1.5 cannot slide down slopes limited to 2 x 0.03 m over 0.5 m."""
    sticky = with_name(parse_object("box:size=0.04,mass=0.03,friction=1.5"), "sticky")
    policy = RetryPolicy(max_retries=2, h_max_m=0.03, t_raise_max_s=1.0)
    config = ReachConfig(
        mode="timed",
        schedule=PassingSchedule(h_raise_m=0.02, t_raise_s=0.5, t_settle_s=0.3),
        retry=policy,
        centring=CentringConfig(timeout_s=0.5),
    )
    task = ReachTask(sticky, LAYOUT.module_center(0), LAYOUT.module_center(1))
    with FabricPlatform(LAYOUT) as platform:
        result = run_reach(platform, task, config)
    assert not result.success
    assert result.outcome == "retries_exhausted"
    assert result.retries == 2
    assert result.transfers == 0
    assert result.modules_visited == [0]


def test_lost_tracking_ends_as_stale_tracking() -> None:
    """With every tracker frame dropped the executor holds the surface level, waits the
    bounded time, and reports stale tracking."""
    config = FabricPlatformConfig(tracker=TrackerConfig(dropout_probability=1.0))
    task = ReachTask(get_object("sphere"), LAYOUT.module_center(0), TARGET_IN_M3)
    with FabricPlatform(LAYOUT, config) as platform:
        result = run_reach(platform, task, ReachConfig(stale_wait_s=0.5))
    assert result.outcome == "stale_tracking"
    assert result.time_s < 2.0

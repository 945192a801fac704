"""The reach executor's logic on the MuJoCo-free mock backend (fast, deterministic)."""

from __future__ import annotations

import itertools

import pytest

from mantagrid.errors import ConfigError, PointOutsideError
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.planning import ManhattanRouter
from mantagrid.platform.mock import MockConfig, MockPlatform
from mantagrid.platform.tracking import TrackerConfig
from mantagrid.recording import MemoryRecorder
from mantagrid.runtime.reach import ReachConfig, ReachProgram, ReachResult, ReachTask, run_reach

LAYOUT = Layout(2, 2)
# a rigid surface with enough drag that a timed pass stops in the next module
DRAGGY = MockConfig(drag_per_s=4.0, static_slope=0.02)
TASK = ReachTask(get_object("sphere"), LAYOUT.module_center(0), (0.3, -0.2))


def test_timed_reach_routes_passes_and_positions() -> None:
    memory = MemoryRecorder()
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        result = run_reach(platform, TASK, ReachConfig(mode="timed"), recorders=[memory])
    events = [event for _, event in memory.events]
    assert result.success and result.outcome == "reached"
    assert result.modules_visited == [0, 1, 3]
    assert result.transfers == 2 and result.retries == 0
    assert result.final_error_m is not None and result.final_error_m < 0.03
    kinds = [e.kind for e in events]
    assert kinds[0] == "route" and kinds[-1] == "reached"
    assert kinds.count("pass_start") == 2 and kinds.count("pass_end") == 2
    assert events[0].data["modules"] == [0, 1, 3]


def test_the_router_is_pluggable() -> None:
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        result = run_reach(
            platform, TASK, ReachConfig(mode="timed"), router=ManhattanRouter("rows-first")
        )
    assert result.modules_visited[:2] == [0, 2]


def test_an_object_sent_off_the_platform_is_lost() -> None:
    with MockPlatform(LAYOUT) as platform:  # little drag: the pass overshoots off the edge
        result = run_reach(platform, TASK, ReachConfig(mode="timed"))
    assert result.outcome == "lost" and not result.success


def test_timeout_is_an_outcome() -> None:
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        result = run_reach(platform, TASK, ReachConfig(mode="timed", timeout_s=1.0))
    assert result.outcome == "timeout"
    assert result.time_s == pytest.approx(1.1, abs=0.11)


def test_stale_tracking_holds_level_then_fails() -> None:
    config = MockConfig(drag_per_s=4.0, tracker=TrackerConfig(dropout_probability=1.0))
    memory = MemoryRecorder()
    with MockPlatform(LAYOUT, config) as platform:
        result = run_reach(platform, TASK, ReachConfig(stale_wait_s=0.5), recorders=[memory])
    assert result.outcome == "stale_tracking"
    requests = [r for step in memory.steps for r in step.requests.values()]
    assert requests  # the program waited for several steps
    # while waiting, the program asked for nothing but the level surface
    assert all(r.phase == "hold" and not r.heights for r in requests)
    assert all(not step.commanded.any() for step in memory.steps)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"mode": "fast"},
        {"direction": "up"},
        {"success": {"threshold_m": 0.0}},
        {"max_replans": -1},
        {"threshold": 0.03},
    ],
)
def test_bad_reach_config(kwargs: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        ReachConfig(**kwargs)  # type: ignore[arg-type]


def test_a_target_outside_the_workspace_is_refused() -> None:
    with pytest.raises(PointOutsideError):
        ReachProgram(LAYOUT, ReachTask(get_object("sphere"), (0.0, 0.0), (2.0, 0.0)))


def _handover_jumps(blend_s: float) -> tuple[str, list[float]]:
    """The outcome of a closed-loop pass M0 -> M1, and the largest change of any commanded
    height from each period to the next over the four periods from the hand-over."""
    memory = MemoryRecorder()
    task = ReachTask(get_object("sphere"), LAYOUT.module_center(0), LAYOUT.module_center(1))
    config = ReachConfig(mode="closed-loop", closed_loop={"handover_blend_s": blend_s})
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        result = run_reach(platform, task, config, recorders=[memory])
    handover = next(e.time_s for _, e in memory.events if e.kind == "handover")
    times = [s.observation.time_s for s in memory.steps]
    first = next(i for i, t in enumerate(times) if t >= handover - 1e-9)
    commanded = [s.commanded for s in memory.steps[first : first + 5]]
    jumps = [float(abs(b - a).max()) for a, b in itertools.pairwise(commanded)]
    return result.outcome, jumps


def test_a_bumpless_hand_over_blends_the_pass_into_the_brake() -> None:
    outcome, at_once = _handover_jumps(0.0)
    assert outcome == "reached"
    blended_outcome, blended = _handover_jumps(0.3)  # three periods of blending
    assert blended_outcome == "reached"
    # at once: the pass's slope gives way to the brake's commands in one period
    assert at_once[0] > 2 * max(blended[:3])


def _single_module_reach(**config: object) -> tuple[ReachResult, list[str]]:
    layout = Layout(1, 1)
    task = ReachTask(get_object("sphere"), (0.0, 0.0), (0.12, -0.1))
    memory = MemoryRecorder()
    with MockPlatform(layout, DRAGGY) as platform:
        result = run_reach(
            platform,
            task,
            ReachConfig.model_validate({"success": {"threshold_m": 0.05}, **config}),
            recorders=[memory],
        )
    return result, [e.data.get("phase", "") for _, e in memory.events if e.kind == "phase"]


def test_refining_goes_on_towards_the_aim_after_the_object_has_settled() -> None:
    plain, plain_phases = _single_module_reach()
    refined, phases = _single_module_reach(refine={"aim_m": 0.01, "max_time_s": 20.0})
    assert plain.success and refined.success
    assert "refine" not in plain_phases and "refine" in phases
    plain_error = plain.final_error_m
    refined_error = refined.final_error_m
    assert plain_error > 0.01  # the success radius alone stops short of the aim here
    assert refined_error < plain_error and refined_error < 0.05
    assert refined.time_s > plain.time_s


def test_refining_for_no_time_ends_where_the_object_settled() -> None:
    plain, _ = _single_module_reach()
    refined, phases = _single_module_reach(refine={"aim_m": 0.01, "max_time_s": 0.0})
    assert "refine" in phases
    assert refined.final_error_m == pytest.approx(plain.final_error_m, abs=0.005)


def test_time_spent_before_the_program_counts_towards_its_timeout() -> None:
    from mantagrid.platform.base import PlacedObject, Scene
    from mantagrid.runtime.reach import continue_reach

    task = ReachTask(get_object("sphere"), LAYOUT.module_center(0), (0.3, -0.2))
    config = ReachConfig(mode="timed", timeout_s=10.0)
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        observation = platform.reset(Scene((PlacedObject(task.obj, *task.start),)))
        program = ReachProgram(LAYOUT, task, config, spent_s=9.0)
        result, _ = continue_reach(platform, program, observation)
    assert result.outcome == "timeout"
    assert result.time_s == pytest.approx(1.1, abs=0.11)  # its own 1 s of the 10

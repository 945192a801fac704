"""Reach tasks on a platform: one object to one target (or several in turn).

The program itself is :class:`~mantagrid.runtime.reach_program.ReachProgram`; its config,
task and result are in :mod:`~mantagrid.runtime.reach_config`. Here: running it through the
episode loop (:func:`run_reach`, :func:`run_reach_sequence`, :func:`continue_reach`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mantagrid.errors import ConfigError
from mantagrid.objects import ObjectSpec
from mantagrid.planning.routes import ModuleRouter
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene
from mantagrid.recording.recorder import Recorder
from mantagrid.runtime.loop import run_episode
from mantagrid.runtime.reach_config import (
    PASS_MODES,
    CentringConfig,
    ClosedLoopConfig,
    LaneConfig,
    Outcome,
    PassMode,
    ReachConfig,
    ReachResult,
    ReachTask,
    SuccessCriteria,
)
from mantagrid.runtime.reach_program import ReachProgram

__all__ = [
    "PASS_MODES",
    "CentringConfig",
    "ClosedLoopConfig",
    "LaneConfig",
    "Outcome",
    "PassMode",
    "ReachConfig",
    "ReachProgram",
    "ReachResult",
    "ReachTask",
    "SuccessCriteria",
    "continue_reach",
    "run_reach",
    "run_reach_sequence",
]


def continue_reach(
    platform: Platform,
    program: ReachProgram,
    observation: Observation,
    *,
    recorders: Sequence[Recorder] = (),
    max_steps: int | None = None,
) -> tuple[ReachResult, Observation]:
    """Run ``program`` on ``platform`` from ``observation`` (no reset) to its end."""
    limit = max_steps or int(
        math.ceil((program.config.timeout_s + 60.0) / platform.control_period_s)
    )
    episode = run_episode(
        platform, [program], observation, max_steps=limit + 1, recorders=recorders
    )
    if program.name not in episode.results:
        raise ConfigError("reach program did not finish within its step limit")  # pragma: no cover
    result: ReachResult = episode.results[program.name]
    return result, episode.observation


def _program(
    platform: Platform,
    task: ReachTask,
    config: ReachConfig | None,
    seed: int,
    router: ModuleRouter | None,
) -> ReachProgram:
    return ReachProgram(
        platform.layout,
        task,
        config,
        period_s=platform.control_period_s,
        stroke_m=(platform.limits.lower_m, platform.limits.upper_m),
        router=router,
        seed=seed,
        dead=platform.dead_actuators,
    )


def run_reach(
    platform: Platform,
    task: ReachTask,
    config: ReachConfig | None = None,
    *,
    seed: int = 0,
    router: ModuleRouter | None = None,
    recorders: Sequence[Recorder] = (),
    max_steps: int | None = None,
) -> ReachResult:
    """Reset ``platform`` with the task's object at its start and run the task to its end."""
    program = _program(platform, task, config, seed, router)
    observation = platform.reset(Scene((PlacedObject(task.obj, *task.start),), seed=seed))
    result, _ = continue_reach(
        platform, program, observation, recorders=recorders, max_steps=max_steps
    )
    return result


def run_reach_sequence(
    platform: Platform,
    obj: ObjectSpec,
    start: tuple[float, float],
    targets: list[tuple[float, float]],
    config: ReachConfig | None = None,
    *,
    seed: int = 0,
    router: ModuleRouter | None = None,
    recorders: Sequence[Recorder] = (),
) -> list[ReachResult]:
    """One reset, then one reach task per target in turn, each starting where the object is.

    Stops at the first failed task; the results so far are returned.
    """
    observation = platform.reset(Scene((PlacedObject(obj, *start),), seed=seed))
    results: list[ReachResult] = []
    for leg, target in enumerate(targets):
        here = observation.objects[obj.name].xy
        program = _program(platform, ReachTask(obj, here, target), config, seed + leg, router)
        result, observation = continue_reach(platform, program, observation, recorders=recorders)
        results.append(result)
        if not result.success:
            break
    return results

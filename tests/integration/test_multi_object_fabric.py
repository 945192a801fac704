"""Several objects at once on the simulated fabric (the paper's §IV-D cases)."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("mujoco")

from mantagrid.experiments.multi_object import case_tasks
from mantagrid.layout import Layout
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig
from mantagrid.runtime.parallel import run_parallel
from mantagrid.runtime.reach import ReachConfig

pytestmark = pytest.mark.sim


def test_two_spheres_on_3x3_reach_their_targets_in_parallel() -> None:
    grid, tasks = case_tasks("3x3-two-spheres")
    with FabricPlatform(Layout.from_grid(grid), FabricPlatformConfig.taut()) as platform:
        result = run_parallel(platform, tasks, ReachConfig())
        truth = platform.true_positions()
    assert result.success, result.to_list()
    for task in tasks:
        reported = result.results[task.name]
        assert reported.final_error_m is not None and reported.final_error_m < 0.03
        # the simulated truth agrees with the tracker (objects still rock a little in the
        # fabric's sag after they have settled)
        x, y, _ = truth[task.name]
        assert math.hypot(x - task.target[0], y - task.target[1]) < 0.035
    # both moved in the same plan steps: the run took about as long as one of them
    assert result.makespan == 2

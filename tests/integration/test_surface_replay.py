"""The speed benchmark's reference: the surface loop's own tiles, stepped again by
``mujoco.rollout`` from the loop's start, end in the loop's state to the bit (on a surface
without the cloth's sideways motion). So the tiles are all that the loop gives MuJoCo, and
the replay's wall time is the physics of exactly the loop's motion
(``benchmarks/surface_speed.py``'s ``loop / replay``)."""

from __future__ import annotations

from collections.abc import Callable
from importlib import resources
from types import ModuleType

import numpy as np
import pytest

pytest.importorskip("mujoco")

import mujoco
from mujoco import rollout

from mantagrid.layout import Layout
from mantagrid.surface.params import load_params

pytestmark = pytest.mark.sim


def test_the_recorded_tiles_replayed_by_rollout_end_in_the_loops_state(
    load_script: Callable[..., ModuleType],
) -> None:
    bench = load_script("surface_speed", "benchmarks")
    layout = Layout.from_grid("3x3")
    scene = bench.CASES["3x3-2obj"].build(layout)
    # the draped sheet's surface without the cloth's motion (with it, the loop also shifts
    # the objects' velocities between steps, which a rollout cannot)
    without_motion = resources.files("mantagrid").joinpath("data/surface-draped-2x2.yaml")
    params = load_params(str(without_motion))
    platform, _ = bench.make_platform(bench.SURFACE, layout, surface_params=params)
    commands = [3.0 * c for c in bench.wave_commands(layout, 12)]  # 0.15 m: objects move
    recording = bench.record_tiles(platform, scene, commands)
    model = platform.model
    assert recording.tiles.shape == (12 * 10, 7 * model.nmocap)
    states, _ = rollout.rollout(
        model,
        mujoco.MjData(model),
        recording.initial_state,
        recording.tiles[None],
        control_spec=bench.TILE_CONTROLS,
        initial_warmstart=recording.warmstart,
    )
    final = states[0, -1, 1 : 1 + model.nq]
    start = recording.initial_state[1 : 1 + model.nq]
    assert np.max(np.abs(final - start)) > 0.005  # the objects moved: not a trivial replay
    np.testing.assert_array_equal(final, recording.final_qpos)
    # and the planner is the class's own again after the recording
    assert platform.tile_planner is not None and "plan" not in vars(platform.tile_planner)
    platform.close()

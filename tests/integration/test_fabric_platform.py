"""The MuJoCo backend: model sizes, the Platform contract, what it detects and reports."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mantagrid.errors import SimulationError
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.checks import check_platform, check_platform_factory
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig, build_model
from mantagrid.platform.tracking import TrackerConfig

pytestmark = pytest.mark.sim


# Pinned model sizes of the taut sheet (4 cells per module side, one margin line).
# A change here changes the physics: update docs/architecture.md with the new numbers.
@pytest.mark.parametrize(
    ("rows", "cols", "expected"),
    [
        (1, 1, {"nbody": 50, "nq": 139, "nv": 139, "nu": 4, "nflexvert": 49, "nflexelem": 72}),
        (2, 2, {"nbody": 122, "nq": 345, "nv": 345, "nu": 9, "nflexvert": 121, "nflexelem": 200}),
        (3, 3, {"nbody": 226, "nq": 643, "nv": 643, "nu": 16, "nflexvert": 225, "nflexelem": 392}),
    ],
)
def test_pinned_model_sizes(rows: int, cols: int, expected: dict[str, int]) -> None:
    sizes = build_model(Layout(rows, cols), FabricPlatformConfig.taut()).sizes
    assert {key: sizes[key] for key in expected} == expected
    assert sizes["nflex"] == 1
    # consistency with the construction: every vertex but the actuator tops is a body with
    # three slide joints, every actuator a body with one
    n_act = (rows + 1) * (cols + 1)
    assert sizes["nv"] == 3 * (sizes["nflexvert"] - n_act) + n_act


def test_objects_add_free_bodies() -> None:
    bare = build_model(Layout(2, 2)).sizes
    with_two = build_model(Layout(2, 2), objects=[get_object("sphere"), get_object("egg")]).sizes
    assert with_two["nbody"] == bare["nbody"] + 2
    assert with_two["nv"] == bare["nv"] + 12
    assert with_two["nq"] == bare["nq"] + 14


def test_fabric_is_held_at_every_actuator_top() -> None:
    layout = Layout(2, 2)
    platform = FabricPlatform(layout)
    platform.reset(Scene())
    commands = np.array([0.1, -0.05, 0.0, 0.15, -0.2, 0.05, 0.0, 0.1, -0.1])
    for _ in range(8):
        obs = platform.apply(commands)
    np.testing.assert_allclose(obs.actuator_heights, commands, atol=0.005)
    rest = platform.config.rest_height_m
    for a, (x, y) in enumerate(layout.actuator_positions):
        assert platform.surface_height(x, y) == pytest.approx(rest + commands[a], abs=0.006)


def test_sim_satisfies_the_platform_contract() -> None:
    layout = Layout(1, 1)
    scene = Scene((PlacedObject(get_object("sphere"), 0.05, 0.05),), seed=3)
    check_platform(FabricPlatform(layout), scene)
    check_platform_factory(lambda: FabricPlatform(layout), scene)


def test_tracker_rate_noise_and_dropouts() -> None:
    config = FabricPlatformConfig(tracker=TrackerConfig(rate_hz=120.0, dropout_probability=0.3))
    platform = FabricPlatform(Layout(1, 1), config)
    platform.reset(Scene((PlacedObject(get_object("sphere"), 0.0, 0.0),), seed=1))
    stamps, valid = [], []
    for _ in range(20):
        pose = platform.apply(platform.level()).objects["sphere"]
        stamps.append(pose.timestamp_s)
        valid.append(pose.valid)
    tracker = platform._tracker
    assert tracker is not None
    # 2 s at 120 Hz, plus the frame at time 0
    assert tracker.frames_taken == pytest.approx(241, abs=1)
    assert 0.15 < tracker.dropouts / (tracker.frames_taken) < 0.45
    assert not all(valid) and any(valid)
    # an invalid pose carries the timestamp of the last good frame, never a future one
    for k, (stamp, ok) in enumerate(zip(stamps, valid, strict=True)):
        now = 0.1 * (k + 1)
        assert stamp <= now + 1e-9
        if ok:
            assert now - stamp < 1 / 120 + 1e-3


def test_object_pushed_under_the_fabric_is_reported() -> None:
    platform = FabricPlatform(Layout(1, 1))
    platform.reset(Scene((PlacedObject(get_object("dice"), 0.0, 0.0),)))
    built = platform.built
    adr = built.object_qpos[0]
    platform.data.qpos[adr + 2] = platform.surface_height(0.0, 0.0) - 0.05
    platform.data.qvel[built.object_dof[0] : built.object_dof[0] + 6] = 0.0
    obs = platform.apply(platform.level())
    kinds = [e.kind for e in obs.events]
    assert "object_below_fabric" in kinds
    # reported once, not on every step
    assert all(
        "object_below_fabric" not in [e.kind for e in platform.apply(platform.level()).events]
        for _ in range(2)
    )


def test_non_finite_state_raises(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder
    platform = FabricPlatform(Layout(1, 1))
    platform.reset(Scene((PlacedObject(get_object("sphere"), 0.0, 0.0),)))
    platform.data.qvel[platform.built.object_dof[0]] = np.nan
    with pytest.raises(SimulationError, match="diverged"):
        platform.apply(platform.level())


def test_out_of_stroke_commands_are_clamped_and_reported() -> None:
    platform = FabricPlatform(Layout(1, 1))
    platform.reset(Scene())
    obs = platform.apply([0.5, -0.5, 0.1, 0.0])
    np.testing.assert_array_equal(obs.applied_commands, [0.2, -0.2, 0.1, 0.0])
    clamp = [e for e in obs.events if e.kind == "command_clamped"]
    assert len(clamp) == 1 and clamp[0].data["actuators"] == [0, 1]
    for _ in range(10):
        obs = platform.apply([0.5, -0.5, 0.1, 0.0])
    assert np.all(obs.actuator_heights <= 0.2 + 1e-3)
    assert np.all(obs.actuator_heights >= -0.2 - 1e-3)

"""ReachEnv: the Gymnasium checker on both ids, seeding, action bounds, termination, and
an episode driven by the geometric PID controller that reaches its target through the env."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
import warnings
from typing import Any

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("mujoco")

import gymnasium
from gymnasium.utils.env_checker import check_env

import mantagrid.rl
from mantagrid.control.position import PositionController, gains_for
from mantagrid.errors import ConfigError
from mantagrid.rl import ENV_IDS, ReachEnv
from mantagrid.rl.actions import MAX_TILT_RAD
from mantagrid.rl.reward import RewardConfig
from mantagrid.runtime.reach_config import SuccessCriteria

pytestmark = pytest.mark.sim


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_check_env_passes_on_both_ids(env_id: str) -> None:
    env = gymnasium.make(env_id)
    try:
        # rendering needs an OpenGL context chosen before MuJoCo is imported: checked in
        # a process of its own below; the checker's warnings are failures here
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


def test_check_env_with_rendering_in_a_process_with_egl() -> None:
    """The full checker, the rgb_array render mode included (MUJOCO_GL=egl)."""
    script = textwrap.dedent(
        """
        import warnings
        import gymnasium
        from gymnasium.utils.env_checker import check_env
        warnings.simplefilter("error")
        env = gymnasium.make("mantagrid.rl:mantagrid/Reach-v0")
        check_env(env.unwrapped)
        frame = gymnasium.make("mantagrid/ReachTilt-v0", render_mode="rgb_array")
        frame.reset(seed=1)
        image = frame.render().astype(int)
        assert image.shape == (360, 480, 3), image.shape
        red = (image[..., 0] > 100) & (image[..., 0] > 2 * image[..., 1])
        assert red.sum() > 20, "the (red) sphere is not in the frame"
        print("rendered", image.shape)
        """
    )
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": os.pathsep.join(sys.path)}
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    if done.returncode != 0 and "OpenGL" in done.stderr + done.stdout:
        pytest.skip(f"no EGL here: {done.stderr.strip().splitlines()[-1]}")
    assert done.returncode == 0, done.stderr
    assert "rendered (360, 480, 3)" in done.stdout


def test_make_by_module_prefix_registers_the_ids() -> None:
    env = gymnasium.make("mantagrid.rl:mantagrid/ReachTilt-v0", grid="2x2")
    try:
        assert isinstance(env.unwrapped, ReachEnv)
        assert env.unwrapped.action_kind == "tilt"
        assert env.unwrapped.layout.grid == "2x2"
        assert env.observation_space.shape == (11 + 9,)
    finally:
        env.close()


def _rollout(env: ReachEnv, seed: int, steps: int) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample() * 0.2)
        out.append(obs)
        if terminated or truncated:
            break
    return out


def test_the_same_seed_gives_the_same_episode() -> None:
    a, b = ReachEnv(obj=None), ReachEnv(obj=None)
    try:
        first, second = _rollout(a, 7, 15), _rollout(b, 7, 15)
        assert len(first) == len(second)
        for x, y in zip(first, second, strict=True):
            np.testing.assert_array_equal(x, y)
        other = _rollout(a, 8, 15)
        assert not np.array_equal(first[0], other[0])  # another seed, another task
    finally:
        a.close()
        b.close()


def test_seeded_tasks_keep_their_margins_and_vary() -> None:
    env = ReachEnv(grid="2x2", obj=None)
    try:
        layout = env.layout
        seen = set()
        for seed in range(12):
            _, info = env.reset(seed=seed)
            seen.add(info["object"])
            tx, ty = info["target"]
            module = layout.module_of(tx, ty)
            cx, cy = layout.module_center(module)
            assert max(abs(tx - cx), abs(ty - cy)) <= layout.pitch_m / 2 - 0.05 + 1e-12
            assert math.dist(info["start"], info["target"]) > 0.06
        assert len(seen) > 2  # random catalogue objects
    finally:
        env.close()


def test_observation_layout() -> None:
    env = ReachEnv(grid="2x2", start=(-0.2, 0.2), target=(0.1, -0.15))
    try:
        obs, info = env.reset(seed=0)
        sl = env.slices
        np.testing.assert_allclose(obs[sl["position"]][:2], (-0.2, 0.2), atol=2e-3)
        np.testing.assert_allclose(obs[sl["target"]], (0.1, -0.15), atol=1e-6)
        np.testing.assert_allclose(obs[sl["error"]], (0.3, -0.35), atol=2e-3)
        assert obs[sl["valid"]][0] == 1.0
        assert obs[sl["heights"]].shape == (9,)
        assert info["module"] == 0 and info["outcome"] == "running"
        obs, *_ = env.step(np.full(9, 0.05, dtype=np.float32))
        np.testing.assert_allclose(obs[sl["heights"]], 0.05, atol=0.01)
    finally:
        env.close()


def test_height_actions_are_bounded_by_the_stroke() -> None:
    env = ReachEnv()
    try:
        limits = env.platform.limits
        assert isinstance(env.action_space, gymnasium.spaces.Box)
        np.testing.assert_array_equal(env.action_space.low, np.float32(limits.lower_m))
        np.testing.assert_array_equal(env.action_space.high, np.float32(limits.upper_m))
        env.reset(seed=0)
        for _ in range(5):
            obs, *_ = env.step(np.array([1.0, 1.0, 1.0, 1.0], dtype=np.float32))
        # commands beyond the stroke are clamped by the platform, never applied
        assert np.all(obs[env.slices["heights"]] <= limits.upper_m + 1e-9)
        with pytest.raises(ConfigError, match="4 values"):
            env.step(np.zeros(3, dtype=np.float32))
        with pytest.raises(ConfigError, match="finite"):
            env.step(np.array([0.0, np.nan, 0.0, 0.0], dtype=np.float32))
    finally:
        env.close()


def test_tilt_actions_map_to_the_corners_as_the_position_controller_does() -> None:
    env = ReachEnv(grid="2x2", action="tilt", start=(0.2, -0.2), target=(0.1, -0.1))
    try:
        assert env.action_space.shape == (2,)
        assert float(env.action_space.high[0]) == pytest.approx(MAX_TILT_RAD)
        env.reset(seed=0)
        assert env.module == 3
        commands = env.commands(np.array([0.1, -0.05], dtype=np.float32))
        corners = env.layout.actuators_of(3)
        controller = PositionController(
            env.layout, 3, gains_for("sphere").model_copy(update={"dither_m": 0.0})
        )
        step = controller.step((0.0, 0.0), (0.0, 0.0))  # zero error: zero tilt, level
        assert all(v == pytest.approx(0.0) for v in step.commands.values())
        from mantagrid.control.position import tilt_commands

        expected = tilt_commands(0.1, -0.05, controller.corners_xy)
        np.testing.assert_allclose(commands[list(corners)], expected, atol=1e-6)
        others = [a for a in range(env.layout.n_actuators) if a not in corners]
        assert np.all(commands[others] == 0.0)
        # +θ_zx raises the +x corners (top-right, bottom-right)
        assert commands[corners[1]] > 0 > commands[corners[0]]
        # a tilt beyond ±20° is clipped to it
        np.testing.assert_allclose(
            env.commands(np.array([5.0, 0.0], dtype=np.float32)),
            env.commands(np.array([MAX_TILT_RAD, 0.0], dtype=np.float32)),
        )
    finally:
        env.close()


def test_a_lost_object_terminates_with_the_penalty() -> None:
    reward = RewardConfig(lost_penalty=7.0)
    env = ReachEnv(start=(0.15, 0.0), target=(-0.1, 0.0), reward=reward, time_limit_s=20.0)
    try:
        env.reset(seed=0)
        slope = np.array([-0.2, 0.2, -0.2, 0.2], dtype=np.float32)  # downhill towards +x
        for _ in range(200):
            _, r, terminated, truncated, info = env.step(slope)
            if terminated or truncated:
                break
        assert terminated and not truncated
        assert info["outcome"] == "lost" and not info["is_success"]
        assert r == pytest.approx(-7.0)
    finally:
        env.close()


def test_truncated_at_the_time_limit() -> None:
    env = ReachEnv(start=(0.1, 0.1), target=(-0.1, -0.1), time_limit_s=1.0)
    try:
        env.reset(seed=0)
        for step in range(1, 11):
            _, r, terminated, truncated, info = env.step(np.zeros(4, dtype=np.float32))
            assert not terminated
            assert truncated == (step == 10)
        assert info["outcome"] == "timeout"
        assert r == pytest.approx(0.0, abs=1e-3)  # level: the object stays; no progress
    finally:
        env.close()


def _pid_episode(env: ReachEnv, seed: int, **options: object) -> tuple[dict[str, object], float]:
    """Drive ``env`` with the geometric PID's tilt (tilt actions) or its corner commands
    (height actions); return the last info and the return."""
    obs, info = env.reset(seed=seed, options=dict(options))
    sl = env.slices
    module = info["module"]
    assert isinstance(module, int)
    controller = PositionController(env.layout, module, gains_for(str(info["object"])))
    total = 0.0
    for _ in range(300):
        position = (float(obs[sl["position"]][0]), float(obs[sl["position"]][1]))
        target = (float(obs[sl["target"]][0]), float(obs[sl["target"]][1]))
        if env.action_kind == "tilt":
            theta_zx, theta_zy, _ = controller.tilt(position, target)
            action = np.array([theta_zx, theta_zy], dtype=np.float32)
        else:
            action = np.zeros(env.layout.n_actuators, dtype=np.float32)
            for actuator, height in controller.step(position, target).commands.items():
                action[actuator] = height
        obs, r, terminated, truncated, info = env.step(action)
        total += float(r)
        if terminated or truncated:
            break
    return info, total


def test_pid_tilt_actions_reach_the_target_on_1x1() -> None:
    success = SuccessCriteria()
    env = gymnasium.make("mantagrid/ReachTilt-v0", grid="1x1").unwrapped
    assert isinstance(env, ReachEnv)
    try:
        for seed in (0, 1):
            info, total = _pid_episode(env, seed)
            assert info["outcome"] == "reached" and info["is_success"] is True
            assert float(info["distance_m"]) < success.threshold_m
            # the executor's rule: settled for settle_time_s (11 periods of 0.1 s, as it
            # accumulates them)
            assert float(info["settled_s"]) >= success.settle_time_s
            assert total > RewardConfig().success_bonus  # the bonus plus the progress
    finally:
        env.close()


def test_pid_height_actions_reach_a_target_inside_the_start_module_on_2x2() -> None:
    env = ReachEnv(grid="2x2", target_in_start_module=True)
    try:
        info, _ = _pid_episode(env, 3)
        assert info["outcome"] == "reached"
        module = env.layout.module_of(*info["target"])  # type: ignore[misc]
        assert module == env.layout.module_of(*info["start"])  # type: ignore[misc]
    finally:
        env.close()


def test_tracker_noise_and_dropouts_reach_the_observation() -> None:
    env = ReachEnv(tracker_noise_m=0.01, tracker_dropout=0.5, start=(0.0, 0.0), target=(0.1, 0.1))
    try:
        obs, _ = env.reset(seed=2)
        valid, xs = [], []
        for _ in range(30):
            obs, *_ = env.step(np.zeros(4, dtype=np.float32))
            valid.append(obs[env.slices["valid"]][0])
            xs.append(obs[env.slices["position"]][0])
        assert 0.0 in valid and 1.0 in valid  # some frames dropped, some seen
        assert np.std(xs) > 0.003  # noisy positions of a resting object
    finally:
        env.close()


def test_mock_backend_and_a_platform_passed_in() -> None:
    from mantagrid.layout import Layout
    from mantagrid.platform.mock import MockPlatform

    env = ReachEnv(backend="mock", grid="2x2")
    try:
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
    finally:
        env.close()
    assert env.platform.closed
    platform = MockPlatform(Layout.from_grid("1x1"))
    env = ReachEnv(platform=platform)
    env.reset(seed=0)
    env.close()
    assert platform.closed  # close() closes the platform
    with pytest.raises(ConfigError, match="differs"):
        ReachEnv(platform=MockPlatform(Layout.from_grid("1x1")), grid="2x2")
    with pytest.raises(ConfigError, match="belong to the platform"):
        ReachEnv(platform=MockPlatform(Layout.from_grid("1x1")), tracker_noise_m=0.01)
    with pytest.raises(ConfigError, match="cannot render"):
        ReachEnv(backend="mock", render_mode="rgb_array")


def test_bad_arguments_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="heights or tilt"):
        ReachEnv(action="joints")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="unknown backend"):
        ReachEnv(backend="nope")
    with pytest.raises(ConfigError, match="outside"):
        ReachEnv(target=(2.0, 0.0))
    with pytest.raises(ConfigError, match="render_mode"):
        ReachEnv(render_mode="human")
    env = ReachEnv()
    try:
        with pytest.raises(ConfigError, match="before reset"):
            env.step(np.zeros(4, dtype=np.float32))
        with pytest.raises(ConfigError, match="reset options"):
            env.reset(options={"colour": "red"})
    finally:
        env.close()


def test_registering_again_is_a_no_op() -> None:
    before = {k: gymnasium.registry[k] for k in ENV_IDS}
    mantagrid.rl.register_envs()
    assert {k: gymnasium.registry[k] for k in ENV_IDS} == before


def test_the_fabric_backend_runs_the_same_env() -> None:
    env = ReachEnv(backend="fabric", action="tilt", tracker_noise_m=0.001)
    try:
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        for _ in range(3):
            obs, _, terminated, truncated, info = env.step(np.array([0.05, 0.0], dtype=np.float32))
            assert env.observation_space.contains(obs)
        assert info["outcome"] == "running" and not (terminated or truncated)
        assert info["time_s"] == pytest.approx(0.3)
    finally:
        env.close()


def test_importing_mantagrid_rl_leaves_pettingzoo_and_mujoco_alone() -> None:
    script = (
        "import sys, mantagrid.rl\n"
        "print('loaded:', sorted(m for m in ('pettingzoo', 'mujoco') if m in sys.modules))\n"
        "from mantagrid.rl import ModulesEnv\n"
        "print('then:', 'pettingzoo' in sys.modules)\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "loaded: []" in done.stdout
    assert "then: True" in done.stdout


def test_the_environments_surface_is_the_taut_sheets_unless_asked() -> None:
    """The learning results were made on the taut sheet's surface: the environments keep it
    as their default (rl.platforms.LEARNING_SURFACE_SHEET), the draped one on request."""
    cases: list[tuple[dict[str, Any], str]] = [
        ({}, "taut"),
        ({"tracker_noise_m": 0.001}, "taut"),
        ({"backend_options": {"fabric": "draped"}}, "draped"),
    ]
    for kwargs, sheet in cases:
        env = ReachEnv(grid="1x1", **kwargs)
        try:
            assert env.platform.sheet == sheet, kwargs
        finally:
            env.close()

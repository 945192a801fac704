"""make_vector_env: ReachEnv in worker processes (AsyncVectorEnv) over the surface backend."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("mujoco")

from gymnasium.vector import AsyncVectorEnv

from mantagrid.errors import ConfigError
from mantagrid.rl import ReachEnv, make_vector_env

pytestmark = pytest.mark.sim


def test_two_processes_step_and_match_single_envs() -> None:
    vec = make_vector_env(2, grid="1x1", action="tilt")
    try:
        assert isinstance(vec, AsyncVectorEnv)
        assert vec.num_envs == 2
        obs, infos = vec.reset(seed=5)
        assert obs.shape == (2, 11 + 4) and obs.dtype == np.float32
        actions = np.array([[0.05, 0.0], [0.0, -0.05]], dtype=np.float32)
        for _ in range(4):
            obs, rewards, terminated, _, infos = vec.step(actions)
        assert rewards.shape == (2,) and terminated.shape == (2,)
        assert list(infos["outcome"]) == ["running", "running"]
    finally:
        vec.close()
    # the processes ran the same episodes as single environments seeded 5 and 6
    for index, seed in enumerate((5, 6)):
        env = ReachEnv(grid="1x1", action="tilt")
        try:
            single, _ = env.reset(seed=seed)
            for _ in range(4):
                single, *_ = env.step(actions[index])
            np.testing.assert_array_equal(obs[index], single)
        finally:
            env.close()


def test_bad_vector_arguments() -> None:
    with pytest.raises(ConfigError, match="n >= 1"):
        make_vector_env(0)
    with pytest.raises(ConfigError, match="not platform"):
        make_vector_env(2, platform=object())

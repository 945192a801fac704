"""The learning example's task, policies and episodes (shared by its three scripts).

The task: ``mantagrid/ReachTilt-v0`` on a 1x1 grid of the surface backend (the taut sheet's
parameters), a sphere from a random start to a random target inside the module (at least
6 cm apart), tilt actions
``(θ_zx, θ_zy)`` of ±20°, 10 s per episode (100 control periods of 0.1 s). Reaching means
the executor's rule: within 3 cm of the target, slower than 5 cm/s, for 1 s.

The learner sees the environment through two fixed rescalings (:class:`LearningView`): the
observation divided by the physical scale of each field (so every entry is of order one)
and the action in ``[-1, 1]`` (times 20°). They are plain functions too, so the evaluation
can drive the raw environment with the trained policy, a random policy and the geometric
PID controller alike (:func:`run_episode`).
"""

from __future__ import annotations

import importlib.util
import math
import statistics
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

LEARN_INSTALL = "pip install 'mantagrid[learn]'"
NEEDED = ("gymnasium", "stable_baselines3", "torch", "mujoco")


def require_learn() -> None:
    """Exit with one line naming the install command when the ``learn`` extra is missing."""
    missing = [name for name in NEEDED if importlib.util.find_spec(name) is None]
    if missing:
        print(
            f"error: the learning example needs {', '.join(missing)}: {LEARN_INSTALL}",
            file=sys.stderr,
        )
        raise SystemExit(2)


ENV_ID = "mantagrid/ReachTilt-v0"
ENV_KWARGS: dict[str, Any] = {
    "grid": "1x1",
    "backend": "surface",
    "backend_options": {"fabric": "taut"},
    "obj": "sphere",
    "time_limit_s": 10.0,
}
"""The task (``gymnasium.make(ENV_ID, **ENV_KWARGS)``). On the taut sheet's surface: the
trained policies and ``docs/rl-learning.md`` were made on it, when it was the surface
backend's default (until 0.6; the default is now the draped sheet's)."""

CURVE_SEEDS = tuple(range(10_000, 10_020))
"""The fixed tasks of the learning curve's evaluations (20 episodes)."""
EVAL_SEED0 = 20_000
"""The evaluation's tasks are seeds EVAL_SEED0, EVAL_SEED0 + 1, ... (apart from the curve's)."""

Policy = Callable[[NDArray[np.float32], dict[str, Any]], NDArray[np.float32]]
"""A policy of the raw environment: (observation, info) → tilt action (radians)."""


def make_env(**overrides: Any) -> Any:
    """The raw task environment (``mantagrid.rl`` registers the ids on import)."""
    import gymnasium

    import mantagrid.rl  # noqa: F401  (registers the ids)

    return gymnasium.make(ENV_ID, **{**ENV_KWARGS, **overrides})


# ---------------------------------------------------------------------- the learner's view
def observation_scale(env: Any) -> NDArray[np.float32]:
    """Per-entry physical scale of the observation: position and target 0.25 m (half a
    module), height 0.05 m, velocity 0.5 m/s, the tracker flag 1, actuator heights 0.2 m."""
    base = env.unwrapped
    slices = base.slices
    scale = np.ones(base.observation_space.shape, dtype=np.float32)
    scale[slices["position"]] = (0.25, 0.25, 0.05)
    scale[slices["velocity"]] = 0.5
    scale[slices["target"]] = 0.25
    scale[slices["error"]] = 0.25
    scale[slices["heights"]] = 0.2
    return scale


def max_tilt(env: Any) -> NDArray[np.float32]:
    """The tilt bound per axis (radians), from the environment's action space."""
    return np.asarray(env.unwrapped.action_space.high, dtype=np.float32)


def make_learning_view(env: Any) -> Any:
    """``env`` as the learner sees it (:class:`LearningView`)."""
    import gymnasium

    class LearningView(gymnasium.Wrapper):  # type: ignore[misc, type-arg]
        """Observation divided by :func:`observation_scale`; action in [-1, 1] × tilt."""

        def __init__(self, inner: Any) -> None:
            super().__init__(inner)
            self.scale = observation_scale(inner)
            self.tilt = max_tilt(inner)
            inner_obs = inner.observation_space
            self.observation_space = gymnasium.spaces.Box(
                (inner_obs.low / self.scale).astype(np.float32),
                (inner_obs.high / self.scale).astype(np.float32),
                dtype=np.float32,
            )
            self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)

        def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
            obs, info = self.env.reset(**kwargs)
            return (obs / self.scale).astype(np.float32), info

        def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
            raw = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0) * self.tilt
            obs, reward, terminated, truncated, info = self.env.step(raw)
            return (obs / self.scale).astype(np.float32), reward, terminated, truncated, info

    return LearningView(env)


# ---------------------------------------------------------------------- policies
def model_policy(model: Any, env: Any, *, deterministic: bool = True) -> Policy:
    """A trained stable-baselines3 model as a policy of the raw environment: the mean action
    (``deterministic``) or actions sampled from the policy's Gaussian, as in training (seed
    torch for repeatable samples)."""
    scale = observation_scale(env)
    tilt = max_tilt(env)

    def act(obs: NDArray[np.float32], info: dict[str, Any]) -> NDArray[np.float32]:
        action, _ = model.predict((obs / scale).astype(np.float32), deterministic=deterministic)
        return np.asarray(np.clip(action, -1.0, 1.0) * tilt, dtype=np.float32)

    return act


def random_policy(env: Any, seed: int) -> Policy:
    """Uniform tilts over the whole action box, from a seeded generator."""
    rng = np.random.default_rng(seed)
    low = env.action_space.low
    high = env.action_space.high

    def act(obs: NDArray[np.float32], info: dict[str, Any]) -> NDArray[np.float32]:
        return np.asarray(rng.uniform(low, high), dtype=np.float32)

    return act


def level_policy() -> Policy:
    """No tilt at all: the surface held level (what an untrained deterministic policy does)."""

    def act(obs: NDArray[np.float32], info: dict[str, Any]) -> NDArray[np.float32]:
        return np.zeros(2, dtype=np.float32)

    return act


def pid_policy(env: Any) -> Policy:
    """The geometric PID controller (``control/position.py``, the object's default gains)
    through the tilt action space: its tilt ``(θ_zx, θ_zy)`` is the action. A new controller
    per episode (the state resets when ``info["time_s"]`` is 0)."""
    from mantagrid.control.position import PositionController, gains_for

    base = env.unwrapped
    slices = base.slices
    state: dict[str, PositionController] = {}

    def act(obs: NDArray[np.float32], info: dict[str, Any]) -> NDArray[np.float32]:
        if info["time_s"] == 0.0 or "controller" not in state:
            state["controller"] = PositionController(
                base.layout, base.module, gains_for(str(info["object"])), period_s=base.period_s
            )
        position = obs[slices["position"]]
        target = obs[slices["target"]]
        theta_zx, theta_zy, _ = state["controller"].tilt(
            (float(position[0]), float(position[1])), (float(target[0]), float(target[1]))
        )
        return np.array([theta_zx, theta_zy], dtype=np.float32)

    return act


# ---------------------------------------------------------------------- episodes
@dataclass(frozen=True)
class EpisodeResult:
    """How one episode ended."""

    seed: int
    success: bool
    outcome: str
    final_error_m: float
    time_to_target_s: float | None
    episode_return: float
    steps: int


def run_episode(env: Any, policy: Policy, seed: int) -> EpisodeResult:
    """One episode of ``policy`` on the task of ``seed``."""
    obs, info = env.reset(seed=seed)
    total = 0.0
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    return EpisodeResult(
        seed=seed,
        success=bool(info["is_success"]),
        outcome=str(info["outcome"]),
        final_error_m=float(info["distance_m"]),
        time_to_target_s=float(info["time_s"]) if info["is_success"] else None,
        episode_return=total,
        steps=steps,
    )


def run_episodes(env: Any, policy: Policy, seeds: Iterable[int]) -> list[EpisodeResult]:
    return [run_episode(env, policy, seed) for seed in seeds]


@dataclass(frozen=True)
class Summary:
    """What a set of episodes shows."""

    episodes: int
    success_rate: float
    mean_return: float
    median_final_error_m: float
    median_time_to_target_s: float | None
    lost: int

    def row(self) -> dict[str, Any]:
        return asdict(self)


def summarise(results: Sequence[EpisodeResult]) -> Summary:
    if not results:
        raise ValueError("no episodes to summarise")
    times = [r.time_to_target_s for r in results if r.time_to_target_s is not None]
    return Summary(
        episodes=len(results),
        success_rate=sum(r.success for r in results) / len(results),
        mean_return=statistics.fmean(r.episode_return for r in results),
        median_final_error_m=statistics.median(r.final_error_m for r in results),
        median_time_to_target_s=statistics.median(times) if times else None,
        lost=sum(r.outcome == "lost" for r in results),
    )


def fmt(value: float | None, digits: int = 3) -> str:
    """A table cell (``–`` for none)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:.{digits}f}"

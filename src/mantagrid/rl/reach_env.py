"""``ReachEnv``: one object to a target, as a Gymnasium environment (``docs/rl.md``).

The environment drives a :class:`~mantagrid.platform.base.Platform`, passed in or built from
a backend name (``surface`` by default: the fast one), one control period (0.1 s) per
:meth:`ReachEnv.step`. A task is an object (chosen, or a random catalogue entry), a start
anywhere in a module and a target at least 5 cm inside a module, drawn from ``np_random``
(:mod:`mantagrid.rl.tasks`): ``reset(seed=...)`` makes episodes reproducible.

Observation: a flat ``Box`` (float32), in this order (:data:`OBSERVATION_FIELDS`)::

    0:3    object position x, y, z (tracked; z from the rest height), m
    3:6    object velocity (finite differences of tracked poses), m/s
    6:8    target x, y, m
    8:10   target − object, x and y, m
    10     1.0 if the tracker saw the object in this frame, else 0.0 (pose held)
    11:    measured actuator heights from rest, one per actuator (row-major), m

Actions (``action=``): ``"heights"``, a command per actuator (m from rest, bounded by the
stroke), or ``"tilt"``, the tilt ``(θ_zx, θ_zy)`` (rad, ±20°) of the module holding the
object, mapped to its four corners as the position controller does
(:mod:`mantagrid.rl.actions`); every other actuator is held level.

Reward: :mod:`mantagrid.rl.reward`. Terminated when the object has reached the target by
the executor's rule (:mod:`mantagrid.rl.track`) or is lost (with ``lost_penalty``);
truncated at ``time_limit_s``. ``info``: ``distance_m``, ``module`` (−1 outside), ``outcome``
(``running``, ``reached``, ``lost``, ``timeout``), ``is_success``, ``time_s``, ``settled_s``,
``object``, ``start``, ``target``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene
from mantagrid.platform.tracking import TrackerConfig
from mantagrid.rl.actions import (
    MAX_TILT_RAD,
    ActionKind,
    check_action_kind,
    tilt_corner_heights,
)
from mantagrid.rl.platforms import build_platform
from mantagrid.rl.reward import RewardConfig, step_reward
from mantagrid.rl.tasks import TaskSampler, check_point, resolve_task_object
from mantagrid.rl.track import ObjectTrack
from mantagrid.runtime.reach_config import SuccessCriteria

ObsArray = NDArray[np.float32]

OBSERVATION_FIELDS: tuple[tuple[str, int], ...] = (
    ("position", 3),
    ("velocity", 3),
    ("target", 2),
    ("error", 2),
    ("valid", 1),
)
"""The observation's fixed head, (name, size) in order; the actuator heights follow."""
HEAD_SIZE = sum(size for _, size in OBSERVATION_FIELDS)
MAX_SPEED_MPS = 5.0
"""Velocities are clipped to ±this in the observation."""


def observation_slices(n_actuators: int) -> dict[str, slice]:
    """Where each field lies in the flat observation (``heights`` last)."""
    out: dict[str, slice] = {}
    start = 0
    for name, size in OBSERVATION_FIELDS:
        out[name] = slice(start, start + size)
        start += size
    out["heights"] = slice(start, start + n_actuators)
    return out


class ReachEnv(gymnasium.Env[ObsArray, NDArray[np.float32]]):
    """One object to a target on a grid and backend (see the module docstring).

    ``platform``: an open platform to drive (its grid is used; :meth:`close` closes it);
    otherwise ``backend`` on ``grid`` with ``backend_options``. ``obj``: a catalogue name,
    a spec string, an :class:`ObjectSpec`, or None / ``"random"``. ``start``, ``target``: fix
    them (else drawn per episode; ``reset(options={"object", "start", "target"})`` fixes one
    episode's). ``tracker_noise_m``, ``tracker_dropout``: the simulated tracker's position
    noise (std per axis) and frame-dropout probability.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        grid: str | None = None,
        backend: str = "surface",
        *,
        platform: Platform | None = None,
        backend_options: Mapping[str, Any] | None = None,
        obj: str | ObjectSpec | None = "sphere",
        action: ActionKind = "heights",
        start: tuple[float, float] | None = None,
        target: tuple[float, float] | None = None,
        target_in_start_module: bool = False,
        time_limit_s: float = 30.0,
        success: SuccessCriteria | None = None,
        reward: RewardConfig | None = None,
        tracker_noise_m: float = 0.0,
        tracker_dropout: float = 0.0,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 360),
    ) -> None:
        self.action_kind = check_action_kind(action)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode {render_mode!r}: only rgb_array (or None)")
        if not (math.isfinite(time_limit_s) and time_limit_s > 0.0):
            raise ConfigError(f"time_limit_s must be positive, got {time_limit_s!r}")
        tracker = TrackerConfig(noise_std_m=tracker_noise_m, dropout_probability=tracker_dropout)
        if platform is None:
            self.platform = build_platform(
                backend, Layout.from_grid(grid or "1x1"), tracker, backend_options
            )
        else:
            if grid is not None and Layout.from_grid(grid).grid != platform.layout.grid:
                raise ConfigError(
                    f"grid {grid!r} differs from the platform's {platform.layout.grid}"
                )
            if tracker != TrackerConfig() or backend_options:
                raise ConfigError(
                    "tracker noise, dropouts and backend options belong to the platform "
                    "you pass in: set them in its config"
                )
            self.platform = platform
        self.layout = self.platform.layout
        self.render_mode = render_mode
        self.render_size = render_size
        if render_mode is not None and not callable(getattr(self.platform, "render", None)):
            raise ConfigError(f"{type(self.platform).__name__} cannot render (no render())")
        self.success = success or SuccessCriteria()
        self.reward_config = reward or RewardConfig()
        self.period_s = self.platform.control_period_s
        self.max_steps = max(1, int(round(time_limit_s / self.period_s)))
        self.sampler = TaskSampler(
            self.layout,
            resolve_task_object(obj),
            target_in_start_module=target_in_start_module,
        )
        self.fixed_start = None if start is None else check_point(self.layout, start, "start")
        self.fixed_target = None if target is None else check_point(self.layout, target, "target")
        limits = self.platform.limits
        n = self.layout.n_actuators
        if self.action_kind == "heights":
            self.action_space = spaces.Box(
                np.float32(limits.lower_m), np.float32(limits.upper_m), (n,), np.float32
            )
        else:
            self.action_space = spaces.Box(
                np.float32(-MAX_TILT_RAD), np.float32(MAX_TILT_RAD), (2,), np.float32
            )
        self._low, self._high = self._bounds()
        self.observation_space = spaces.Box(self._low, self._high, dtype=np.float32)
        self._action_size = n if self.action_kind == "heights" else 2
        self.slices = observation_slices(n)
        self._track: ObjectTrack | None = None
        self._obs: Observation | None = None
        self._spec: ObjectSpec | None = None
        self._start: tuple[float, float] = (0.0, 0.0)
        self._module = 0
        self._steps = 0

    # ------------------------------------------------------------------ spaces
    def _bounds(self) -> tuple[ObsArray, ObsArray]:
        half_w = self.layout.width_m / 2 + 0.5
        half_h = self.layout.height_m / 2 + 0.5
        limits = self.platform.limits
        n = self.layout.n_actuators
        span = max(self.layout.width_m, self.layout.height_m) + 1.0
        low = [-half_w, -half_h, -2.0, *[-MAX_SPEED_MPS] * 3]
        high = [half_w, half_h, 2.0, *[MAX_SPEED_MPS] * 3]
        low += [-self.layout.width_m / 2, -self.layout.height_m / 2, -span, -span, 0.0]
        high += [self.layout.width_m / 2, self.layout.height_m / 2, span, span, 1.0]
        low += [limits.lower_m] * n
        high += [limits.upper_m] * n
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"object", "start", "target"})
        if unknown:
            raise ConfigError(f"reset options: object, start, target; not {', '.join(unknown)}")
        rng = self.np_random
        spec, start, target = self.sampler.sample(rng)
        if "object" in options:
            chosen = resolve_task_object(options["object"])
            spec = chosen if chosen is not None else self.sampler.object_for(rng)
        start = self.fixed_start or start
        target = self.fixed_target or target
        if "start" in options:
            start = check_point(self.layout, options["start"], "start")
        if "target" in options:
            target = check_point(self.layout, options["target"], "target")
        scene = Scene((PlacedObject(spec, *start),), seed=int(rng.integers(2**31 - 1)))
        obs = self.platform.reset(scene)
        self._spec, self._start, self._steps = spec, start, 0
        self._track = ObjectTrack(spec.name, target, self.success, self.period_s)
        self._track.update(obs, self.layout, first=True)
        self._obs = obs
        self._module = self.layout.module_of(*start)
        return self._observation(), self._info("running")

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[ObsArray, SupportsFloat, bool, bool, dict[str, Any]]:
        track = self._track
        if track is None:
            raise ConfigError("step() before reset(): reset the environment first")
        before = track.distance_m
        obs = self.platform.apply(self.commands(action))
        self._obs = obs
        self._steps += 1
        track.update(obs, self.layout)
        module = self.layout.module_at(float(track.position[0]), float(track.position[1]))
        if module is not None:
            self._module = module
        reward = step_reward(
            self.reward_config, before, track.distance_m, reached=track.reached, lost=track.lost
        )
        terminated = track.reached or track.lost
        truncated = not terminated and self._steps >= self.max_steps
        outcome = "timeout" if truncated else track.outcome
        return self._observation(), reward, terminated, truncated, self._info(outcome)

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            return None
        render = getattr(self.platform, "render")  # noqa: B009 - checked in __init__
        width, height = self.render_size
        return np.asarray(render(width=width, height=height), dtype=np.uint8)

    def close(self) -> None:
        self.platform.close()
        super().close()

    # ------------------------------------------------------------------ helpers
    @property
    def module(self) -> int:
        """The module holding the object (the last one it was seen in)."""
        return self._module

    @property
    def target(self) -> tuple[float, float]:
        if self._track is None:
            raise ConfigError("no task before reset()")
        return self._track.target

    def commands(self, action: NDArray[np.float32] | Any) -> NDArray[np.float64]:
        """The command vector of an action (heights: as given, the platform clamps them;
        tilt: clipped to ±20°, on the corners of the module holding the object)."""
        values = np.asarray(action, dtype=float).reshape(-1)
        if values.shape != (self._action_size,):
            raise ConfigError(
                f"a {self.action_kind} action has {self._action_size} values, got {values.size}"
            )
        if not np.all(np.isfinite(values)):
            raise ConfigError("actions must be finite (got NaN or infinity)")
        if self.action_kind == "heights":
            return values
        theta = np.clip(values, -MAX_TILT_RAD, MAX_TILT_RAD)
        commands = np.zeros(self.layout.n_actuators)
        for actuator, height in tilt_corner_heights(
            self.layout, self._module, float(theta[0]), float(theta[1])
        ).items():
            commands[actuator] = height
        return commands

    def _observation(self) -> ObsArray:
        track, obs = self._track, self._obs
        assert track is not None and obs is not None
        rest = self.platform.limits.rest_height_m
        position = track.position - np.array([0.0, 0.0, rest])
        velocity = np.clip(track.velocity, -MAX_SPEED_MPS, MAX_SPEED_MPS)
        target = np.asarray(track.target)
        vector = np.concatenate(
            [
                position,
                velocity,
                target,
                target - position[:2],
                [1.0 if track.valid else 0.0],
                obs.actuator_heights,
            ]
        )
        return np.clip(vector.astype(np.float32), self._low, self._high)

    def _info(self, outcome: str) -> dict[str, Any]:
        track = self._track
        assert track is not None and self._spec is not None and self._obs is not None
        module = self.layout.module_at(float(track.position[0]), float(track.position[1]))
        return {
            "distance_m": track.distance_m,
            "module": -1 if module is None else module,
            "outcome": outcome,
            "is_success": track.reached,
            "time_s": self._obs.time_s,
            "settled_s": track.settled_s,
            "object": self._spec.name,
            "start": self._start,
            "target": track.target,
        }

"""``ModulesEnv``: one agent per module, as a PettingZoo ``ParallelEnv`` (``docs/rl.md``).

Decentralised control of many objects: agent ``"M<m>"`` acts on module ``m``'s four corners
(``action="heights"``: four commands, top-left, top-right, bottom-left, bottom-right, m from
rest, bounded by the stroke; ``action="tilt"``: the module's tilt ``(θ_zx, θ_zy)``, mapped
to its corners as the position controller does, :mod:`mantagrid.rl.actions`). Neighbouring
modules share corners; every step the agents' requests go through the runtime's arbiter
(:func:`mantagrid.control.arbiter.arbitrate`, ``tie_break="module"``) with these roles:

* ``positioning``: the agent's module holds an object that has not reached its target;
* ``compensation``: it holds only objects that have reached theirs;
* ``hold``: it holds none (and an agent that sent no action asks for level corners).

A shared corner goes to the highest role; between equal roles, to the lower module id.
So the agent whose module holds an object still on its way wins, ties to the lower module.

Observation of each agent (``Box``, float32, :data:`AGENT_FIELDS`), about the object
nearest its module centre (tracked poses), in the module's own frame::

    0      1.0 if that object lies in the agent's module, else 0.0
    1:3    object position relative to the module centre, m
    3:5    object velocity x, y (finite differences), m/s
    5:7    its target relative to the module centre, m
    7:9    target − object, m
    9      1.0 if the tracker saw it in this frame
    10     1.0 if it has reached its target
    11:15  the module's four corner heights (measured), m

Reward of an agent: the reward of :mod:`mantagrid.rl.reward` for every object its module
held when the step began. Each object follows the executor's success rule
(:mod:`mantagrid.rl.track`); the episode ends for every agent when all objects have reached
their targets or one is lost (terminated), or at ``time_limit_s`` (truncated).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from pettingzoo import ParallelEnv

from mantagrid.control.arbiter import ActuatorRequest, Arbitration, Role, arbitrate
from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec, with_name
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
from mantagrid.rl.tasks import TaskSampler, check_point, resolve_task_object, sample_many
from mantagrid.rl.track import ObjectTrack
from mantagrid.runtime.reach_config import SuccessCriteria

ObsArray = NDArray[np.float32]
AGENT_FIELDS: tuple[tuple[str, int], ...] = (
    ("holds", 1),
    ("position", 2),
    ("velocity", 2),
    ("target", 2),
    ("error", 2),
    ("valid", 1),
    ("reached", 1),
    ("corners", 4),
)
"""Each agent's observation, (name, size) in order."""
AGENT_OBS_SIZE = sum(size for _, size in AGENT_FIELDS)
MAX_SPEED_MPS = 5.0


def _object_choices(
    objects: int | Sequence[str | ObjectSpec | None], obj: str | ObjectSpec | None, layout: Layout
) -> tuple[ObjectSpec | None, ...]:
    """The object of each episode's tasks (``None``: drawn from the catalogue), checked."""
    if isinstance(objects, bool):
        raise ConfigError(f"objects: a count or a list of objects, not {objects!r}")
    if isinstance(objects, int):
        if objects < 1:
            raise ConfigError(f"objects must be at least 1, got {objects}")
        choices: list[ObjectSpec | None] = [resolve_task_object(obj)] * objects
    else:
        choices = [resolve_task_object(o) for o in objects]
        if not choices:
            raise ConfigError("objects: give at least one")
    if len(choices) > layout.n_modules:
        raise ConfigError(
            f"{len(choices)} objects on a {layout.grid} grid: at most one per module "
            f"({layout.n_modules})"
        )
    return tuple(choices)


def agent_name(module: int) -> str:
    return f"M{module}"


class ModulesEnv(ParallelEnv[str, ObsArray, NDArray[np.float32]]):  # type: ignore[misc]
    """One agent per module, many objects (see the module docstring).

    ``objects``: how many objects (each ``obj``: a catalogue name, a spec, None / ``"random"``
    for a random catalogue object per episode) or a sequence of them; named
    ``<name>_<i>``. At most one per module. Other arguments as
    :class:`~mantagrid.rl.reach_env.ReachEnv`'s.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012
        "name": "mantagrid_modules_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 10,
    }

    def __init__(
        self,
        grid: str | None = None,
        backend: str = "surface",
        *,
        platform: Platform | None = None,
        backend_options: Mapping[str, Any] | None = None,
        objects: int | Sequence[str | ObjectSpec | None] = 2,
        obj: str | ObjectSpec | None = "sphere",
        action: ActionKind = "heights",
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
            platform = build_platform(
                backend, Layout.from_grid(grid or "2x2"), tracker, backend_options
            )
        elif tracker != TrackerConfig() or backend_options:
            raise ConfigError(
                "tracker noise, dropouts and backend options belong to the platform you pass "
                "in: set them in its config"
            )
        elif grid is not None and Layout.from_grid(grid).grid != platform.layout.grid:
            raise ConfigError(f"grid {grid!r} differs from the platform's {platform.layout.grid}")
        self.platform = platform
        self.layout = platform.layout
        if render_mode is not None and not callable(getattr(platform, "render", None)):
            raise ConfigError(f"{type(platform).__name__} cannot render (no render())")
        self.render_mode = render_mode
        self.render_size = render_size
        self.object_choices = _object_choices(objects, obj, self.layout)
        self.sampler = TaskSampler(self.layout, None, target_in_start_module=target_in_start_module)
        self.success = success or SuccessCriteria()
        self.reward_config = reward or RewardConfig()
        self.period_s = platform.control_period_s
        self.max_steps = max(1, int(round(time_limit_s / self.period_s)))
        self.possible_agents = [agent_name(m) for m in range(self.layout.n_modules)]
        self.agents: list[str] = []
        limits = platform.limits
        if self.action_kind == "heights":
            act: spaces.Box = spaces.Box(
                np.float32(limits.lower_m), np.float32(limits.upper_m), (4,), np.float32
            )
        else:
            act = spaces.Box(np.float32(-MAX_TILT_RAD), np.float32(MAX_TILT_RAD), (2,), np.float32)
        self._obs_low, self._obs_high = self._bounds()
        self.observation_spaces = {
            a: spaces.Box(self._obs_low, self._obs_high, dtype=np.float32)
            for a in self.possible_agents
        }
        self.action_spaces = {
            a: spaces.Box(act.low, act.high, dtype=np.float32) for a in self.possible_agents
        }
        self._rng = np.random.default_rng()
        self._tracks: list[ObjectTrack] = []
        self._obs: Observation | None = None
        self._steps = 0
        self.last_arbitration: Arbitration | None = None
        """The arbiter's answer of the last step (contested corners in its records)."""

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Space[Any]:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space[Any]:
        return self.action_spaces[agent]

    def _bounds(self) -> tuple[ObsArray, ObsArray]:
        far = max(self.layout.width_m, self.layout.height_m) + 1.0
        limits = self.platform.limits
        low = [0.0, -far, -far, -MAX_SPEED_MPS, -MAX_SPEED_MPS]
        high = [1.0, far, far, MAX_SPEED_MPS, MAX_SPEED_MPS]
        low += [-far] * 4 + [0.0, 0.0] + [limits.lower_m] * 4
        high += [far] * 4 + [1.0, 1.0] + [limits.upper_m] * 4
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    # ------------------------------------------------------------------ PettingZoo API
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, ObsArray], dict[str, dict[str, Any]]]:
        """A new episode; ``seed`` makes it reproducible (then each agent's action space is
        seeded from it too). ``options``: ``starts`` and ``targets``, one (x, y) per object,
        fix this episode's; other keys are ignored (PettingZoo's API test passes one)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            for index, agent in enumerate(self.possible_agents):
                self.action_spaces[agent].seed(seed + 1 + index)
        rng = self._rng
        specs = tuple(
            _named(choice if choice is not None else self.sampler.object_for(rng), i)
            for i, choice in enumerate(self.object_choices)
        )
        tasks = sample_many(self.sampler, specs, rng)
        options = options or {}
        for key, column in (("starts", 0), ("targets", 1)):
            if key in options:
                points = list(options[key])
                if len(points) != len(specs):
                    raise ConfigError(f"{key}: one (x, y) per object ({len(specs)})")
                checked = [check_point(self.layout, p, f"{key}[{i}]") for i, p in enumerate(points)]
                tasks = tuple(
                    (c, t) if column == 0 else (s, c)
                    for c, (s, t) in zip(checked, tasks, strict=True)
                )
        scene = Scene(
            tuple(
                PlacedObject(spec, *start) for spec, (start, _) in zip(specs, tasks, strict=True)
            ),
            seed=int(rng.integers(2**31 - 1)),
        )
        obs = self.platform.reset(scene)
        self._obs = obs
        self._steps = 0
        self._tracks = [
            ObjectTrack(spec.name, target, self.success, self.period_s)
            for spec, (_, target) in zip(specs, tasks, strict=True)
        ]
        for track in self._tracks:
            track.update(obs, self.layout, first=True)
        self.agents = list(self.possible_agents)
        self.last_arbitration = None
        holders = self._holders()
        roles = self._roles(holders)
        return self._observations(), {
            a: self._agent_info(m, holders, roles, "running", ())
            for m, a in enumerate(self.possible_agents)
        }

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[
        dict[str, ObsArray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        if not self.agents:
            raise ConfigError("step() with no live agents: reset the environment first")
        unknown = sorted(set(actions) - set(self.possible_agents))
        if unknown:
            raise ConfigError(f"actions for unknown agents {', '.join(unknown)}")
        holders = self._holders()
        roles = self._roles(holders)
        requests = []
        for module, agent in enumerate(self.possible_agents):
            if agent in actions:
                heights = self.corner_commands(module, actions[agent])
                role = roles[module]
            else:
                heights = dict.fromkeys(self.layout.actuators_of(module), 0.0)
                role = "hold"
            requests.append(ActuatorRequest(agent, role, module, heights, role))
        arbitration = arbitrate(requests, tie_break="module", layout=self.layout)
        self.last_arbitration = arbitration
        commands = np.zeros(self.layout.n_actuators)
        for actuator, height in arbitration.heights.items():
            commands[actuator] = height
        before = [track.distance_m for track in self._tracks]
        was_reached = [track.reached for track in self._tracks]
        obs = self.platform.apply(commands)
        self._obs = obs
        self._steps += 1
        rewards = dict.fromkeys(self.possible_agents, 0.0)
        for index, track in enumerate(self._tracks):
            track.update(obs, self.layout)
            holder = holders[index]
            if holder is None or was_reached[index]:
                continue
            rewards[agent_name(holder)] += step_reward(
                self.reward_config,
                before[index],
                track.distance_m,
                reached=track.reached,
                lost=track.lost,
            )
        lost = any(track.lost for track in self._tracks)
        done = lost or all(track.reached for track in self._tracks)
        timeout = not done and self._steps >= self.max_steps
        outcome = "lost" if lost else "reached" if done else "timeout" if timeout else "running"
        new_holders = self._holders()
        new_roles = self._roles(new_holders)
        infos = {
            agent: self._agent_info(m, new_holders, new_roles, outcome, arbitration.records)
            for m, agent in enumerate(self.possible_agents)
        }
        observations = self._observations()
        terminations = dict.fromkeys(self.possible_agents, done)
        truncations = dict.fromkeys(self.possible_agents, timeout)
        if done or timeout:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            return None
        render = getattr(self.platform, "render")  # noqa: B009 - checked in __init__
        width, height = self.render_size
        return np.asarray(render(width=width, height=height), dtype=np.uint8)

    def close(self) -> None:
        self.platform.close()

    # ------------------------------------------------------------------ helpers
    @property
    def tracks(self) -> tuple[ObjectTrack, ...]:
        """Each object's tracked state (position, target, reached, lost)."""
        return tuple(self._tracks)

    def corner_commands(self, module: int, action: Any) -> dict[int, float]:
        """{actuator: command} of an agent's action on its four corners."""
        values = np.asarray(action, dtype=float).reshape(-1)
        size = 4 if self.action_kind == "heights" else 2
        if values.shape != (size,):
            raise ConfigError(
                f"a {self.action_kind} action of {agent_name(module)} has {size} values, "
                f"got {values.size}"
            )
        if not np.all(np.isfinite(values)):
            raise ConfigError("actions must be finite (got NaN or infinity)")
        if self.action_kind == "heights":
            limits = self.platform.limits
            clipped = np.clip(values, limits.lower_m, limits.upper_m)
            return {
                a: float(h) for a, h in zip(self.layout.actuators_of(module), clipped, strict=True)
            }
        theta = np.clip(values, -MAX_TILT_RAD, MAX_TILT_RAD)
        return tilt_corner_heights(self.layout, module, float(theta[0]), float(theta[1]))

    def _holders(self) -> list[int | None]:
        """The module holding each object now (by its tracked position)."""
        return [
            self.layout.module_at(float(t.position[0]), float(t.position[1])) for t in self._tracks
        ]

    def _roles(self, holders: list[int | None]) -> list[Role]:
        roles: list[Role] = ["hold"] * self.layout.n_modules
        for track, module in zip(self._tracks, holders, strict=True):
            if module is None:
                continue
            if not track.reached:
                roles[module] = "positioning"
            elif roles[module] == "hold":
                roles[module] = "compensation"
        return roles

    def _observations(self) -> dict[str, ObsArray]:
        obs = self._obs
        assert obs is not None
        heights = obs.actuator_heights
        out: dict[str, ObsArray] = {}
        for module in range(self.layout.n_modules):
            centre = np.asarray(self.layout.module_center(module))
            track = min(
                self._tracks,
                key=lambda t: float(np.hypot(*(t.position[:2] - centre))),
            )
            inside = self.layout.module_at(float(track.position[0]), float(track.position[1]))
            position = track.position[:2] - centre
            target = np.asarray(track.target) - centre
            corners = heights[list(self.layout.actuators_of(module))]
            vector = np.concatenate(
                [
                    [1.0 if inside == module else 0.0],
                    position,
                    np.clip(track.velocity[:2], -MAX_SPEED_MPS, MAX_SPEED_MPS),
                    target,
                    target - position,
                    [1.0 if track.valid else 0.0],
                    [1.0 if track.reached else 0.0],
                    corners,
                ]
            )
            out[agent_name(module)] = np.clip(
                vector.astype(np.float32), self._obs_low, self._obs_high
            )
        return out

    def _agent_info(
        self,
        module: int,
        holders: list[int | None],
        roles: list[Role],
        outcome: str,
        records: tuple[Any, ...],
    ) -> dict[str, Any]:
        agent = agent_name(module)
        return {
            "holds": tuple(
                t.name for t, m in zip(self._tracks, holders, strict=True) if m == module
            ),
            "role": roles[module],
            "outcome": outcome,
            "lost_corners": tuple(r.actuator for r in records if agent in r.losers),
            "distance_m": {t.name: t.distance_m for t in self._tracks},
        }


def _named(spec: ObjectSpec, index: int) -> ObjectSpec:
    return with_name(spec, f"{spec.name}_{index}")

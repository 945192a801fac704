"""The Platform contract checker (mantagrid.platform.checks): it passes good backends and
catches deliberately broken ones."""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable

import numpy as np
import pytest
from numpy.typing import ArrayLike

from mantagrid.errors import PlatformContractError, PlatformError
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import (
    FloatArray,
    Observation,
    PlacedObject,
    Platform,
    Scene,
    TrackedPose,
)
from mantagrid.platform.checks import check_platform, check_platform_factory
from mantagrid.platform.mock import MockConfig, MockPlatform
from mantagrid.platform.tracking import TrackerConfig

LAYOUT = Layout(2, 2, pitch_m=0.5)
SCENE = Scene(
    (
        PlacedObject(get_object("sphere"), -0.25, 0.25),
        PlacedObject(get_object("egg"), 0.25, -0.25, yaw_rad=0.5),
    ),
    seed=4,
)


# ---------------------------------------------------------------------------- good backends


@pytest.mark.parametrize(
    "config",
    [
        MockConfig(),
        MockConfig(tracker=TrackerConfig(noise_std_m=0.002, dropout_probability=0.3)),
        MockConfig(timestep_s=0.03, actuator_time_constant_s=0.0),
    ],
    ids=["default", "noisy-tracker", "coarse-step"],
)
def test_mock_passes(config: MockConfig) -> None:
    platform = MockPlatform(LAYOUT, config)
    check_platform(platform, SCENE)
    assert not platform.closed
    check_platform_factory(lambda: MockPlatform(LAYOUT, config), SCENE)


def test_mock_passes_other_grids_and_periods() -> None:
    layout = Layout(1, 3, pitch_m=0.3)
    scene = Scene((PlacedObject(get_object("dice"), 0.0, 0.0),))
    check_platform_factory(lambda: MockPlatform(layout, control_period_s=0.05), scene)
    check_platform_factory(lambda: MockPlatform(layout), Scene())


def test_factory_closes_what_it_builds() -> None:
    built: list[Platform] = []

    def factory() -> Platform:
        platform = MockPlatform(LAYOUT)
        built.append(platform)
        return platform

    check_platform_factory(factory, SCENE)
    assert len(built) == 2
    assert all(p.closed for p in built)


class TinyPlatform(Platform):
    """A minimal correct backend: objects never move and actuators reach commands at once."""

    def _reset(self, scene: Scene) -> Observation:
        self._time = 0.0
        self._steps = 0
        self._applied = np.zeros(self.n_actuators)
        self._poses = {
            o.name: TrackedPose(
                o.name, np.array([o.x, o.y, 0.7]), np.array([1.0, 0, 0, 0]), True, 0.0
            )
            for o in scene.objects
        }
        return self._observe()

    def _apply(self, applied: FloatArray) -> Observation:
        self._steps += 1
        self._time = self._steps * self.control_period_s
        self._applied = applied.copy()
        return self._observe()

    def _observe(self) -> Observation:
        return Observation(
            time_s=self._time,
            objects=dict(self._poses),
            actuator_heights=self._applied.copy(),
            applied_commands=self._applied.copy(),
        )


def test_tiny_platform_passes() -> None:
    check_platform(TinyPlatform(LAYOUT), SCENE)
    check_platform_factory(lambda: TinyPlatform(LAYOUT), SCENE)


# ---------------------------------------------------------------------------- broken backends


class FrozenClock(TinyPlatform):
    def _apply(self, applied: FloatArray) -> Observation:
        super()._apply(applied)
        self._time = 0.0
        return self._observe()


class HalfClock(TinyPlatform):
    def _apply(self, applied: FloatArray) -> Observation:
        super()._apply(applied)
        self._time = self._steps * self.control_period_s / 2
        return self._observe()


class LateStart(TinyPlatform):
    def _reset(self, scene: Scene) -> Observation:
        super()._reset(scene)
        self._time = self.control_period_s
        return self._observe()


class IgnoresCommands(TinyPlatform):
    def _observe(self) -> Observation:
        obs = super()._observe()
        return Observation(obs.time_s, obs.objects, obs.actuator_heights, np.zeros(9))


class NotLevelAfterReset(TinyPlatform):
    def _reset(self, scene: Scene) -> Observation:
        super()._reset(scene)
        self._applied = np.full(self.n_actuators, 0.05)
        return self._observe()


class ReportsRequestedNotClamped(TinyPlatform):
    def apply(self, commands: ArrayLike) -> Observation:
        obs = super().apply(commands)
        raw = np.asarray(commands, dtype=float)
        return Observation(obs.time_s, obs.objects, obs.actuator_heights, raw, obs.events)


class NoClampEvent(TinyPlatform):
    def apply(self, commands: ArrayLike) -> Observation:
        obs = super().apply(commands)
        return Observation(obs.time_s, obs.objects, obs.actuator_heights, obs.applied_commands)


class SpuriousClampEvent(TinyPlatform):
    def apply(self, commands: ArrayLike) -> Observation:
        obs = super().apply(np.asarray(commands, dtype=float) * 10)
        return Observation(
            obs.time_s, obs.objects, obs.actuator_heights, obs.applied_commands / 10, obs.events
        )


class MissingObject(TinyPlatform):
    def _observe(self) -> Observation:
        obs = super()._observe()
        objects = dict(itertools.islice(obs.objects.items(), 1))
        return Observation(obs.time_s, objects, obs.actuator_heights, obs.applied_commands)


class MisnamedPose(TinyPlatform):
    def _observe(self) -> Observation:
        obs = super()._observe()
        objects = {
            k: TrackedPose("x" + k, p.position, p.quaternion, p.valid, p.timestamp_s)
            for k, p in obs.objects.items()
        }
        return Observation(obs.time_s, objects, obs.actuator_heights, obs.applied_commands)


class BadQuaternion(TinyPlatform):
    def _observe(self) -> Observation:
        obs = super()._observe()
        objects = {
            k: TrackedPose(k, p.position, p.quaternion * 2, p.valid, p.timestamp_s)
            for k, p in obs.objects.items()
        }
        return Observation(obs.time_s, objects, obs.actuator_heights, obs.applied_commands)


class ShortHeights(TinyPlatform):
    def _observe(self) -> Observation:
        obs = super()._observe()
        return Observation(obs.time_s, obs.objects, obs.actuator_heights[:-1], obs.applied_commands)


class NanHeights(TinyPlatform):
    def _observe(self) -> Observation:
        obs = super()._observe()
        heights = obs.actuator_heights.copy()
        heights[2] = np.nan
        return Observation(obs.time_s, obs.objects, heights, obs.applied_commands)


class ListEvents(TinyPlatform):
    def _observe(self) -> Observation:
        obs = super()._observe()
        return Observation(
            obs.time_s,
            obs.objects,
            obs.actuator_heights,
            obs.applied_commands,
            events=["happened"],  # type: ignore[arg-type]
        )


class AcceptsWrongLength(TinyPlatform):
    def check_commands(self, commands: ArrayLike) -> FloatArray:
        arr = np.asarray(commands, dtype=float).reshape(-1)
        return np.resize(arr, self.n_actuators)


class AcceptsNaN(TinyPlatform):
    def check_commands(self, commands: ArrayLike) -> FloatArray:
        arr = np.nan_to_num(np.asarray(commands, dtype=float).reshape(-1))
        return super().check_commands(arr)


class RaisesValueError(TinyPlatform):
    def check_commands(self, commands: ArrayLike) -> FloatArray:
        try:
            return super().check_commands(commands)
        except PlatformError as err:
            raise ValueError(str(err)) from None


class AdvancesOnBadCommands(TinyPlatform):
    def check_commands(self, commands: ArrayLike) -> FloatArray:
        try:
            return super().check_commands(commands)
        except PlatformError:
            self._steps += 1
            raise


class RaisesOnApply(TinyPlatform):
    def _apply(self, applied: FloatArray) -> Observation:
        raise RuntimeError("hardware on fire")


class AppliesBeforeReset(TinyPlatform):
    def apply(self, commands: ArrayLike) -> Observation:
        if self._scene is None:
            self.reset(Scene())
        return super().apply(commands)


_instances = itertools.count()


class Nondeterministic(TinyPlatform):
    def __init__(self, layout: Layout) -> None:
        super().__init__(layout)
        self._offset = next(_instances) * 1e-6

    def _apply(self, applied: FloatArray) -> Observation:
        obs = super()._apply(applied)
        objects = {
            k: TrackedPose(
                k, p.position + self._offset * self._steps, p.quaternion, True, obs.time_s
            )
            for k, p in obs.objects.items()
        }
        return Observation(obs.time_s, objects, obs.actuator_heights, obs.applied_commands)


class ForgetfulReset(TinyPlatform):
    """A second reset leaves the objects slightly off their start points."""

    def _reset(self, scene: Scene) -> Observation:
        self._resets = getattr(self, "_resets", -1) + 1
        obs = super()._reset(scene)
        self._poses = {
            k: TrackedPose(k, p.position + 0.001 * self._resets, p.quaternion, True, 0.0)
            for k, p in obs.objects.items()
        }
        return self._observe()


class CloseTwiceFails(TinyPlatform):
    def close(self) -> None:
        if self._closed:
            raise RuntimeError("already closed")
        super().close()


class UsableAfterClose(TinyPlatform):
    def _check_open(self) -> None:
        pass


class NeverClosed(TinyPlatform):
    @property
    def closed(self) -> bool:
        return False


BROKEN_SINGLE: list[tuple[type[TinyPlatform], str]] = [
    (FrozenClock, "apply.time"),
    (HalfClock, "apply.time"),
    (LateStart, "reset.time"),
    (IgnoresCommands, "apply.applied"),
    (NotLevelAfterReset, "reset.level"),
    (ReportsRequestedNotClamped, "apply.clamp"),
    (NoClampEvent, "apply.clamp"),
    (SpuriousClampEvent, "apply.applied"),
    (MissingObject, "obs.objects"),
    (MisnamedPose, "obs.objects"),
    (BadQuaternion, "obs.objects"),
    (ShortHeights, "obs.actuators"),
    (NanHeights, "obs.actuators"),
    (ListEvents, "obs.events"),
    (AcceptsWrongLength, "apply.bad_commands"),
    (AcceptsNaN, "apply.bad_commands"),
    (RaisesValueError, "apply.bad_commands"),
    (AdvancesOnBadCommands, "apply.bad_commands"),
    (RaisesOnApply, "apply.type"),
]


@pytest.mark.parametrize(
    ("cls", "rule"), BROKEN_SINGLE, ids=[cls.__name__ for cls, _ in BROKEN_SINGLE]
)
def test_check_platform_catches(cls: type[TinyPlatform], rule: str) -> None:
    with pytest.raises(PlatformContractError, match=re.escape(f"[{rule}]")):
        check_platform(cls(LAYOUT), SCENE)
    # the factory checker runs the same rules
    with pytest.raises(PlatformContractError, match=re.escape(f"[{rule}]")):
        check_platform_factory(lambda: cls(LAYOUT), SCENE)


def _not_a_platform() -> Platform:
    return object()  # type: ignore[return-value]


BROKEN_FACTORY: list[tuple[Callable[[], Platform], str, str]] = [
    (lambda: AppliesBeforeReset(LAYOUT), "apply.before_reset", "AppliesBeforeReset"),
    (lambda: Nondeterministic(LAYOUT), "determinism", "Nondeterministic"),
    (lambda: ForgetfulReset(LAYOUT), "reset.repeatable", "ForgetfulReset"),
    (lambda: CloseTwiceFails(LAYOUT), "close", "CloseTwiceFails"),
    (lambda: UsableAfterClose(LAYOUT), "close", "UsableAfterClose"),
    (lambda: NeverClosed(LAYOUT), "close", "NeverClosed"),
    (lambda: _not_a_platform(), "factory.type", "NotAPlatform"),
]


@pytest.mark.parametrize(
    ("factory", "rule"),
    [(f, r) for f, r, _ in BROKEN_FACTORY],
    ids=[name for _, _, name in BROKEN_FACTORY],
)
def test_check_platform_factory_catches(factory: Callable[[], Platform], rule: str) -> None:
    with pytest.raises(PlatformContractError, match=re.escape(f"[{rule}]")):
        check_platform_factory(factory, SCENE)


def test_factory_only_rules_pass_check_platform() -> None:
    """What needs fresh platforms is out of reach of check_platform alone."""
    for cls in (AppliesBeforeReset, Nondeterministic, CloseTwiceFails, UsableAfterClose):
        check_platform(cls(LAYOUT), SCENE)


def test_contract_error_is_an_assertion_error_with_the_rule() -> None:
    with pytest.raises(AssertionError) as info:
        check_platform(FrozenClock(LAYOUT), SCENE)
    assert str(info.value).startswith("[apply.time]")
    assert "control_period_s" in str(info.value)


def test_not_a_platform() -> None:
    with pytest.raises(PlatformContractError, match=r"\[factory.type\]"):
        check_platform(object(), SCENE)  # type: ignore[arg-type]

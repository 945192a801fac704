"""A contract checker for Platform backends, in the spirit of Gymnasium's ``check_env``.

:func:`check_platform` exercises one platform (reset, a few applies, bad commands);
:func:`check_platform_factory` builds fresh platforms to check what needs a fresh one too
(apply before reset, determinism, close). Both raise
:class:`~mantagrid.errors.PlatformContractError` whose message starts with the name of the
broken rule in brackets, for instance ``[apply.time] ...``. They use few ``apply()`` calls
(four for :func:`check_platform`, eight for :func:`check_platform_factory`) so that slow
backends can be checked too.

Rules:

- ``reset.type``: :meth:`Platform.reset` returns an :class:`Observation`;
- ``reset.time``: its ``time_s`` is 0.0;
- ``reset.level``: its ``applied_commands`` are the level command (all zero);
- ``obs.objects``: one :class:`TrackedPose` per scene object, keyed by and named after it,
  with a finite (3,) position, a unit (4,) quaternion, a bool ``valid`` and a finite
  timestamp;
- ``obs.actuators``: ``actuator_heights`` and ``applied_commands`` have shape
  ``(n_actuators,)`` and are finite;
- ``obs.events``: ``events`` is a tuple of :class:`Event`;
- ``apply.type`` / ``apply.time``: :meth:`Platform.apply` returns an observation whose time
  advanced by ``control_period_s`` (within 1e-9);
- ``apply.applied``: in-stroke commands come back unchanged in ``applied_commands``, with no
  ``command_clamped`` event;
- ``apply.clamp``: out-of-stroke commands come back clamped to the limits, with a
  ``command_clamped`` event;
- ``apply.bad_commands``: a wrong-length or NaN command raises
  :class:`~mantagrid.errors.PlatformError` and leaves the platform usable (the next apply
  works and time has not moved);
- ``factory.type``: the factory returns a :class:`Platform`;
- ``apply.before_reset``: apply on a fresh platform raises ``PlatformError``;
- ``determinism``: two fresh platforms given the same scene and commands return identical
  observations;
- ``reset.repeatable``: resetting a used platform to the scene gives the same observation as
  resetting a fresh one;
- ``close``: close is idempotent, ``closed`` becomes True, apply and reset after close raise
  ``PlatformError``.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from typing import NoReturn, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from mantagrid.errors import PlatformContractError, PlatformError
from mantagrid.events import Event
from mantagrid.platform.base import (
    FloatArray,
    Observation,
    Platform,
    Scene,
    TrackedPose,
)

TIME_TOL_S = 1e-9
COMMAND_TOL_M = 1e-12


def _fail(rule: str, detail: str) -> NoReturn:
    raise PlatformContractError(f"[{rule}] {detail}")


_T = TypeVar("_T")


def _call(rule: str, what: str, fn: Callable[[], _T]) -> _T:
    """Run ``fn``; an unexpected exception becomes a contract error for ``rule``."""
    try:
        return fn()
    except PlatformContractError:
        raise
    except Exception as err:
        raise PlatformContractError(f"[{rule}] {what} raised {type(err).__name__}: {err}") from err


def _reset(platform: Platform, scene: Scene) -> Observation:
    return _call("reset.type", "reset(scene)", lambda: platform.reset(scene))


def _apply(platform: Platform, commands: ArrayLike, rule: str) -> Observation:
    return _call(rule, "apply(commands)", lambda: platform.apply(commands))


def _check_vector(name: str, value: object, n: int) -> FloatArray:
    if not isinstance(value, np.ndarray):
        _fail("obs.actuators", f"{name} must be a numpy array, got {type(value).__name__}")
    if value.shape != (n,):
        _fail(
            "obs.actuators", f"{name} must have shape ({n},) (one per actuator), got {value.shape}"
        )
    if not np.issubdtype(value.dtype, np.number) or not np.all(np.isfinite(value)):
        _fail("obs.actuators", f"{name} must be finite numbers, got {value!r}")
    return value.astype(float)


def _check_observation(obs: object, platform: Platform, scene: Scene, where: str) -> Observation:
    rule = "reset.type" if where == "reset" else "apply.type"
    if not isinstance(obs, Observation):
        _fail(rule, f"{where} must return an Observation, got {type(obs).__name__}")
    if not isinstance(obs.time_s, (int, float)) or not np.isfinite(obs.time_s):
        _fail(rule, f"{where}: time_s must be a finite number, got {obs.time_s!r}")
    names = tuple(obs.objects.keys())
    if sorted(names) != sorted(scene.names) or len(names) != len(scene.names):
        _fail(
            "obs.objects",
            f"{where}: tracked objects must be exactly the scene's {list(scene.names)}, "
            f"got {list(names)}",
        )
    for key, pose in obs.objects.items():
        if not isinstance(pose, TrackedPose):
            _fail("obs.objects", f"{where}: pose of {key!r} is a {type(pose).__name__}")
        if pose.name != key:
            _fail("obs.objects", f"{where}: pose stored under {key!r} is named {pose.name!r}")
        position = np.asarray(pose.position)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            _fail("obs.objects", f"{where}: position of {key!r} must be 3 finite numbers")
        quat = np.asarray(pose.quaternion)
        if quat.shape != (4,) or not np.all(np.isfinite(quat)):
            _fail("obs.objects", f"{where}: quaternion of {key!r} must be 4 finite numbers")
        if abs(float(np.linalg.norm(quat)) - 1.0) > 1e-6:
            _fail("obs.objects", f"{where}: quaternion of {key!r} is not unit: {quat}")
        if not isinstance(pose.valid, (bool, np.bool_)):
            _fail("obs.objects", f"{where}: valid of {key!r} must be a bool")
        if not np.isfinite(pose.timestamp_s):
            _fail("obs.objects", f"{where}: timestamp of {key!r} must be finite")
    n = platform.n_actuators
    _check_vector(f"{where}: actuator_heights", obs.actuator_heights, n)
    _check_vector(f"{where}: applied_commands", obs.applied_commands, n)
    if not isinstance(obs.events, tuple) or not all(isinstance(e, Event) for e in obs.events):
        _fail("obs.events", f"{where}: events must be a tuple of Event")
    return obs


def _check_advance(before: Observation, after: Observation, platform: Platform, what: str) -> None:
    step = after.time_s - before.time_s
    if abs(step - platform.control_period_s) > TIME_TOL_S:
        _fail(
            "apply.time",
            f"{what}: time must advance by control_period_s={platform.control_period_s} s, "
            f"went from {before.time_s!r} to {after.time_s!r}",
        )


def _kinds(obs: Observation) -> list[str]:
    return [e.kind for e in obs.events]


def _in_stroke_pattern(platform: Platform) -> FloatArray:
    """A non-level command well inside the stroke (a ramp across the actuators)."""
    lim = platform.limits
    return np.linspace(0.5 * lim.lower_m, 0.5 * lim.upper_m, platform.n_actuators)


def check_platform(platform: Platform, scene: Scene) -> None:
    """Exercise ``platform`` on ``scene``; raise :class:`PlatformContractError` on a broken rule.

    Uses four ``apply()`` calls. The platform is left open and reset to ``scene`` (in a state
    after those calls); reset it again before using it.
    """
    _exercise(platform, scene)


def _exercise(platform: Platform, scene: Scene) -> list[Observation]:
    """The checks of :func:`check_platform`; returns the observations it got, in order."""
    if not isinstance(platform, Platform):
        _fail("factory.type", f"expected a Platform, got {type(platform).__name__}")
    n = platform.n_actuators
    seen = [_check_reset(platform, scene)]
    level = platform.level()
    seen.append(_check_step(platform, scene, seen[-1], level, "apply(level)"))
    _check_applied(seen[-1], np.zeros(n), "apply(level)")
    ramp = _in_stroke_pattern(platform)
    seen.append(_check_step(platform, scene, seen[-1], ramp, "apply(in-stroke)"))
    _check_applied(seen[-1], ramp, "apply(in-stroke)")
    seen.append(_check_clamp(platform, scene, seen[-1]))
    _check_bad_commands_refused(platform)
    seen.append(_check_usable_after_bad_commands(platform, scene, seen[-1], level))
    return seen


def _check_reset(platform: Platform, scene: Scene) -> Observation:
    """Reset: a valid observation at time 0 with the level command in force."""
    obs = _check_observation(_reset(platform, scene), platform, scene, "reset")
    if obs.time_s != 0.0:
        _fail("reset.time", f"reset must return time_s == 0.0, got {obs.time_s!r}")
    if np.any(np.abs(obs.applied_commands) > COMMAND_TOL_M):
        _fail(
            "reset.level",
            f"reset must leave the level command in force, got {obs.applied_commands}",
        )
    return obs


def _check_step(
    platform: Platform,
    scene: Scene,
    prev: Observation,
    commands: FloatArray,
    what: str,
    rule: str = "apply.type",
) -> Observation:
    """One apply: a valid observation, one control period after ``prev``."""
    obs = _check_observation(_apply(platform, commands, rule), platform, scene, what)
    _check_advance(prev, obs, platform, what)
    return obs


def _check_clamp(platform: Platform, scene: Scene, prev: Observation) -> Observation:
    """Out of stroke (the first actuator above, the second below, the rest level): applied
    clamped to the limits, with a ``command_clamped`` event."""
    n = platform.n_actuators
    lim = platform.limits
    wild = np.zeros(n)
    wild[0] = lim.upper_m + 0.05
    wild[1] = lim.lower_m - 0.05
    expected = np.zeros(n)
    expected[0], expected[1] = lim.upper_m, lim.lower_m
    obs = _check_step(platform, scene, prev, wild, "apply(out-of-stroke)", "apply.clamp")
    if not np.allclose(obs.applied_commands, expected, rtol=0.0, atol=COMMAND_TOL_M):
        _fail(
            "apply.clamp",
            f"out-of-stroke commands {wild[:2].tolist()} must be applied clamped to the "
            f"limits {expected[:2].tolist()}, got {obs.applied_commands[:2].tolist()}",
        )
    if "command_clamped" not in _kinds(obs):
        _fail("apply.clamp", f"clamping must emit a 'command_clamped' event, got {_kinds(obs)}")
    return obs


def _check_bad_commands_refused(platform: Platform) -> None:
    """Wrong-length and non-finite commands raise :class:`PlatformError`."""
    n = platform.n_actuators
    bad: Sequence[tuple[str, FloatArray]] = (
        ("too long", np.zeros(n + 1)),
        ("too short", np.zeros(n - 1)),
        ("NaN", np.where(np.arange(n) == 0, np.nan, 0.0)),
        ("infinite", np.where(np.arange(n) == n - 1, np.inf, 0.0)),
    )
    for label, commands in bad:
        try:
            platform.apply(commands)
        except PlatformError:
            continue
        except Exception as err:
            _fail(
                "apply.bad_commands",
                f"a {label} command must raise PlatformError, raised {type(err).__name__}: {err}",
            )
        _fail("apply.bad_commands", f"a {label} command must raise PlatformError, it was accepted")


def _check_usable_after_bad_commands(
    platform: Platform, scene: Scene, prev: Observation, level: FloatArray
) -> Observation:
    """After refused commands the next (level) apply works and time moved by one period."""
    what = "apply after bad commands"
    obs = _check_observation(_apply(platform, level, "apply.bad_commands"), platform, scene, what)
    if abs(obs.time_s - prev.time_s - platform.control_period_s) > TIME_TOL_S:
        _fail(
            "apply.bad_commands",
            "rejected commands must not advance time or break the platform: after them time "
            f"went from {prev.time_s!r} to {obs.time_s!r} in one apply",
        )
    _check_applied(obs, np.zeros(platform.n_actuators), what)
    return obs


def _check_applied(obs: Observation, commanded: FloatArray, what: str) -> None:
    if not np.allclose(obs.applied_commands, commanded, rtol=0.0, atol=COMMAND_TOL_M):
        worst = int(np.argmax(np.abs(obs.applied_commands - commanded)))
        _fail(
            "apply.applied",
            f"{what}: in-stroke commands must come back unchanged in applied_commands; "
            f"actuator {worst} commanded {commanded[worst]!r}, "
            f"applied {obs.applied_commands[worst]!r}",
        )
    if "command_clamped" in _kinds(obs):
        _fail("apply.applied", f"{what}: in-stroke commands must not emit 'command_clamped'")


def _same_observation(a: Observation, b: Observation) -> str | None:
    """None if identical, else what differs."""
    if a.time_s != b.time_s:
        return f"time_s {a.time_s!r} != {b.time_s!r}"
    if list(a.objects) != list(b.objects):
        return f"objects {list(a.objects)} != {list(b.objects)}"
    for name, pa in a.objects.items():
        pb = b.objects[name]
        if not np.array_equal(pa.position, pb.position):
            return f"position of {name!r} {pa.position} != {pb.position}"
        if not np.array_equal(pa.quaternion, pb.quaternion):
            return f"quaternion of {name!r} {pa.quaternion} != {pb.quaternion}"
        if pa.valid != pb.valid or pa.timestamp_s != pb.timestamp_s:
            return f"validity/timestamp of {name!r} differ"
    if not np.array_equal(a.actuator_heights, b.actuator_heights):
        return "actuator_heights differ"
    if not np.array_equal(a.applied_commands, b.applied_commands):
        return "applied_commands differ"
    ea = [(e.time_s, e.kind, e.message) for e in a.events]
    eb = [(e.time_s, e.kind, e.message) for e in b.events]
    if ea != eb:
        return f"events {ea} != {eb}"
    return None


def _build(factory: Callable[[], Platform]) -> Platform:
    platform = _call("factory.type", "factory()", factory)
    if not isinstance(platform, Platform):
        _fail("factory.type", f"the factory must return a Platform, got {type(platform).__name__}")
    return platform


def check_platform_factory(factory: Callable[[], Platform], scene: Scene) -> None:
    """Check every rule, building fresh platforms with ``factory`` where a rule needs one.

    Builds two platforms (both closed at the end): checks apply before reset on the first,
    runs :func:`check_platform` on both and compares what they observed (determinism),
    resets the first again (repeatable reset) and closes it (close rules). Eight ``apply()``
    calls in all.
    """
    first = _build(factory)
    second: Platform | None = None
    try:
        try:
            first.apply(first.level())
        except PlatformError:
            pass
        except Exception as err:
            _fail(
                "apply.before_reset",
                f"apply before reset must raise PlatformError, raised {type(err).__name__}: {err}",
            )
        else:
            _fail("apply.before_reset", "apply before reset must raise PlatformError, it worked")

        run_a = _exercise(first, scene)
        second = _build(factory)
        run_b = _exercise(second, scene)
        for index, (a, b) in enumerate(zip(run_a, run_b, strict=True)):
            diff = _same_observation(a, b)
            if diff is not None:
                step = "reset" if index == 0 else f"apply #{index}"
                _fail(
                    "determinism",
                    f"two fresh platforms given the same scene and commands differ after "
                    f"{step}: {diff}",
                )
        again = _check_observation(_reset(first, scene), first, scene, "reset")
        diff = _same_observation(run_a[0], again)
        if diff is not None:
            _fail(
                "reset.repeatable",
                f"resetting a used platform must give the same observation as a fresh one: {diff}",
            )

        _check_close(first, scene)
    finally:
        for platform in (first, second):
            if platform is not None:
                with contextlib.suppress(Exception):  # a close failure is reported above
                    platform.close()


def _check_close(platform: Platform, scene: Scene) -> None:
    _call("close", "close()", platform.close)
    _call("close", "a second close()", platform.close)
    if not platform.closed:
        _fail("close", "closed must be True after close()")
    actions: tuple[tuple[str, Callable[[], Observation]], ...] = (
        ("apply", lambda: platform.apply(platform.level())),
        ("reset", lambda: platform.reset(scene)),
    )
    for what, action in actions:
        try:
            action()
        except PlatformError:
            continue
        except Exception as err:
            _fail(
                "close",
                f"{what} after close must raise PlatformError, raised {type(err).__name__}: {err}",
            )
        _fail("close", f"{what} after close must raise PlatformError, it worked")

"""The one episode loop on the MuJoCo-free mock backend: what it sends, what it records."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mantagrid.control.arbiter import ActuatorRequest
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import Observation, PlacedObject, Scene
from mantagrid.platform.mock import MockPlatform
from mantagrid.recording import MemoryRecorder, RunFolder, RunRecorder, read_events
from mantagrid.recording.trajectory import actuator_array, read_trajectory
from mantagrid.runtime.loop import run_episode
from mantagrid.runtime.programs import GeneratorProgram, ProgramGenerator, request

LAYOUT = Layout(2, 2)
M0 = LAYOUT.actuators_of(0)


def _platform() -> tuple[MockPlatform, Observation]:
    platform = MockPlatform(LAYOUT)
    obs = platform.reset(Scene((PlacedObject(get_object("sphere"), *LAYOUT.module_center(3)),)))
    return platform, obs


def constant(name: str, phase: str, heights: Mapping[int, float], steps: int) -> ProgramGenerator:
    """Requests ``heights`` for ``steps`` periods, then returns how many it saw."""
    yield request(name, phase, heights)
    seen = 0
    for _ in range(steps):
        obs = yield request(name, phase, heights)
        assert isinstance(obs, Observation)
        seen += 1
    return seen


class EventfulProgram:
    """A program with events of its own: one per step."""

    name = "talker"

    def __init__(self, steps: int) -> None:
        self.events: list[Event] = []
        self.steps = steps

    def run(self) -> ProgramGenerator:
        obs = yield request(self.name, "hold", {})
        for k in range(self.steps):
            self.events.append(Event(obs.time_s, "said", f"step {k}"))
            obs = yield request(self.name, "hold", {})
        return "done"


def test_a_clamped_command_is_recorded_before_clamping_and_its_event_once(
    tmp_path: Path,
) -> None:
    """Two defects of the old loops: ``cmd`` held the applied command, and every platform
    event was written twice."""
    platform, obs = _platform()
    too_high = dict.fromkeys(M0, 0.3)  # the stroke is ±0.2 m
    with RunFolder(tmp_path / "run") as folder:
        episode = run_episode(
            platform,
            [GeneratorProgram("up", constant("up", "position", too_high, 3))],
            obs,
            max_steps=10,
            recorders=[RunRecorder(folder)],
        )
    assert episode.results == {"up": 3} and episode.steps == 3
    table = read_trajectory(tmp_path / "run")
    np.testing.assert_allclose(actuator_array(table, "cmd")[:, list(M0)], 0.3)
    np.testing.assert_allclose(actuator_array(table, "applied")[:, list(M0)], 0.2)
    events = read_events(tmp_path / "run")
    clamped = [e for e in events if e["kind"] == "command_clamped"]
    assert len(clamped) == 3  # one per period
    assert [e["time_s"] for e in clamped] == pytest.approx([0.1, 0.2, 0.3])


def test_program_events_reach_every_recorder_once_in_order() -> None:
    platform, obs = _platform()
    first, second = MemoryRecorder(), MemoryRecorder()
    episode = run_episode(
        platform, [EventfulProgram(4)], obs, max_steps=20, recorders=[first, second]
    )
    assert episode.results == {"talker": "done"}
    for memory in (first, second):
        assert [(s, e.message) for s, e in memory.events] == [
            ("talker", f"step {k}") for k in range(4)
        ]
    assert len(first.steps) == 4


def test_contested_actuators_go_to_the_higher_role_and_are_recorded() -> None:
    platform, obs = _platform()
    shared = LAYOUT.shared_actuators(0, 1)  # A1, A4
    passing = constant("a", "pass", dict.fromkeys(LAYOUT.actuators_of(0), 0.05), 2)
    holding = constant("b", "hold", dict.fromkeys(LAYOUT.actuators_of(1), -0.05), 2)
    memory = MemoryRecorder()
    run_episode(
        platform,
        [GeneratorProgram("b", holding), GeneratorProgram("a", passing)],
        obs,
        max_steps=10,
        recorders=[memory],
    )
    step = memory.steps[0]
    assert {r.actuator for r in step.arbitrations} == set(shared)
    assert all(r.winner == "a" and r.losers == ("b",) for r in step.arbitrations)
    for actuator in shared:
        assert step.commanded[actuator] == pytest.approx(0.05)
    own_b = set(LAYOUT.actuators_of(1)) - set(shared)
    assert all(step.commanded[a] == pytest.approx(-0.05) for a in own_b)
    others = set(range(LAYOUT.n_actuators)) - set(LAYOUT.actuators_of(0)) - own_b
    assert all(step.commanded[a] == 0.0 for a in others)  # the rest is level


def test_max_steps_ends_the_episode_and_names_the_unfinished() -> None:
    platform, obs = _platform()
    closed: list[str] = []

    def endless() -> ProgramGenerator:
        try:
            while True:
                yield request("endless", "hold", {})
        finally:
            closed.append("endless")

    episode = run_episode(platform, [GeneratorProgram("endless", endless())], obs, max_steps=5)
    assert episode.steps == 5 and episode.unfinished == ["endless"] and episode.results == {}
    assert closed == ["endless"]
    assert episode.observation.time_s == pytest.approx(0.5)


def test_a_supervisor_replaces_the_programs_without_applying_a_period() -> None:
    platform, obs = _platform()
    seen: list[float] = []

    def watcher(name: str) -> ProgramGenerator:
        current = yield request(name, "hold", {})
        for _ in range(2):
            seen.append(current.time_s)
            current = yield request(name, "hold", {})
        return name

    class Replace:
        def __init__(self) -> None:
            self.events: list[Event] = []
            self.calls = 0

        def finished(self, name: str, result: Any) -> None:
            return None

        def between(self, observation: Observation, running: Mapping[str, Any]) -> Any:
            self.calls += 1
            if self.calls == 2:  # after the first program's second step
                self.events.append(Event(observation.time_s, "replan", "swap"))
                return {"new": GeneratorProgram("new", watcher("new"))}
            return None

    memory = MemoryRecorder()
    episode = run_episode(
        platform,
        [GeneratorProgram("old", watcher("old"))],
        obs,
        max_steps=20,
        recorders=[memory],
        supervisor=Replace(),
    )
    # old saw t=0.0 and 0.1; the replacement starts on the same observation (t=0.1)
    assert seen == pytest.approx([0.0, 0.1, 0.1, 0.2])
    assert episode.results == {"new": "new"}
    assert [(s, e.kind) for s, e in memory.events] == [(None, "replan")]
    assert [round(s.observation.time_s, 3) for s in memory.steps] == [0.1, 0.2, 0.3]


def test_a_compensator_writes_only_free_actuators() -> None:
    platform, obs = _platform()
    m0 = dict.fromkeys(LAYOUT.actuators_of(0), 0.02)

    class Lift:
        def writes(
            self, requests: Mapping[str, ActuatorRequest], heights: Mapping[int, float], o: Any
        ) -> list[ActuatorRequest]:
            assert heights == m0  # what the programs alone arbitrate to
            free = {a: 0.1 for a in range(LAYOUT.n_actuators) if a not in heights}
            return [ActuatorRequest("comp", "compensation", 3, free, "compensation")]

    memory = MemoryRecorder()
    run_episode(
        platform,
        [GeneratorProgram("p", constant("p", "position", m0, 1))],
        obs,
        max_steps=5,
        recorders=[memory],
        compensator=Lift(),
    )
    commanded = memory.steps[0].commanded
    for actuator in range(LAYOUT.n_actuators):
        expected = 0.02 if actuator in m0 else 0.1
        assert commanded[actuator] == pytest.approx(expected)
    assert memory.steps[0].arbitrations == ()  # nothing contested

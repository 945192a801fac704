"""The one episode loop: programs on a platform at the control rate, with recorders.

:func:`run_episode` runs any number of :mod:`programs <mantagrid.runtime.programs>` on one
:class:`~mantagrid.platform.base.Platform` from a given observation (the caller resets the
platform). Every control period:

1. every running program gets the last observation and returns its request (or its result:
   it has ended); its new events go to the recorders;
2. a :class:`Supervisor`, if there is one, may replace the running programs (the parallel
   executor's replanning): then nothing is applied this period and the new programs get the
   same observation;
3. the requests, and a :class:`Compensator`'s requests for the free actuators, are merged
   by the shared-actuator :func:`arbiter <mantagrid.control.arbiter.arbitrate>` (one writer
   per actuator, every contested actuator recorded) over the level command;
4. the platform applies the command vector for one period; the recorders get a
   :class:`~mantagrid.recording.recorder.StepRecord` (observation, the command before
   clamping, requests, arbitrations).

The loop ends when no program runs (after at least ``min_steps`` periods) or after
``max_steps`` periods; the programs still
running then are closed and named in :attr:`Episode.unfinished`. Logging happens here and
only here: whatever a run records, it records through its recorders.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from mantagrid.control.arbiter import ActuatorRequest, ArbitrationRecord, arbitrate
from mantagrid.errors import ConfigError
from mantagrid.events import Event
from mantagrid.interrupts import deferred
from mantagrid.platform.base import FloatArray, Observation, Platform
from mantagrid.recording.recorder import Recorder, StepRecord
from mantagrid.runtime.programs import Program, ProgramGenerator
from mantagrid.runtime.watch import watchers


class Compensator(Protocol):
    """Requests for actuators no program asks for, to protect other objects."""

    def writes(
        self,
        requests: Mapping[str, ActuatorRequest],
        heights: Mapping[int, float],
        observation: Observation,
    ) -> list[ActuatorRequest]:
        """``requests``: this period's, by program; ``heights``: what the programs' requests
        alone arbitrate to; ``observation``: the one the programs decided on."""


class Supervisor(Protocol):
    """Watches the running programs and may replace them between two periods."""

    @property
    def events(self) -> list[Event]:
        """The supervisor's own events (the loop reads the new ones each period)."""

    def finished(self, name: str, result: Any) -> None:
        """Program ``name`` has ended with ``result``."""

    def between(
        self, observation: Observation, running: Mapping[str, Program]
    ) -> Mapping[str, Program] | None:
        """After every program stepped: a new set of programs to run instead (they start at
        once and get ``observation``), or None to go on."""


@dataclass
class Episode:
    """How an episode ended."""

    results: dict[str, Any]
    """Each ended program's return value, by name (in the order they ended)."""
    observation: Observation
    """The last observation."""
    steps: int
    """Control periods applied."""
    unfinished: list[str] = field(default_factory=list)
    """Programs still running when ``max_steps`` was reached (closed by the loop)."""


class _Running:
    """A started program: its generator, and how many of its events were handed on."""

    def __init__(self, program: Program) -> None:
        self.program = program
        self.generator: ProgramGenerator = program.run()
        self.seen = len(program.events)
        next(self.generator)  # the first request is not applied

    def new_events(self) -> list[Event]:
        events = self.program.events[self.seen :]
        self.seen = len(self.program.events)
        return events


class _Hub:
    """The recorders, called together."""

    def __init__(self, recorders: Sequence[Recorder]) -> None:
        self.recorders = tuple(recorders)

    def events(self, events: Sequence[Event], source: str | None) -> None:
        for event in events:
            for recorder in self.recorders:
                recorder.record_event(event, source)

    def step(self, record: StepRecord) -> None:
        for recorder in self.recorders:
            recorder.record_step(record)


def _start(programs: Sequence[Program] | Mapping[str, Program]) -> dict[str, _Running]:
    items = list(programs.values()) if isinstance(programs, Mapping) else list(programs)
    names = [p.name for p in items]
    if len(set(names)) != len(names):
        raise ConfigError(f"program names in an episode must be unique, got {names}")
    return {p.name: _Running(p) for p in items}


def command_vector(platform: Platform, heights: Mapping[int, float]) -> FloatArray:
    """The level command with ``heights`` written over it."""
    commands = np.array(platform.level(), dtype=float)
    for actuator, height in heights.items():
        commands[actuator] = height
    return commands


def mix(
    requests: Mapping[str, ActuatorRequest],
    observation: Observation,
    compensator: Compensator | None,
) -> tuple[dict[int, float], tuple[ArbitrationRecord, ...]]:
    """One height per requested actuator: the programs' requests and the compensation's,
    arbitrated."""
    writes = [r for r in requests.values() if r.heights]
    if compensator is not None:
        programs_only = arbitrate(writes).heights
        writes += compensator.writes(requests, programs_only, observation)
    decision = arbitrate(writes)
    return decision.heights, decision.records


def run_episode(
    platform: Platform,
    programs: Sequence[Program] | Mapping[str, Program],
    observation: Observation,
    *,
    max_steps: int,
    recorders: Sequence[Recorder] = (),
    compensator: Compensator | None = None,
    supervisor: Supervisor | None = None,
    min_steps: int = 0,
) -> Episode:
    """Run ``programs`` on ``platform`` from ``observation`` until they end (see the module
    docstring), but for at least ``min_steps`` periods (holding the level command when no
    program runs: a run of parked objects only still observes them). An enclosing
    :func:`~mantagrid.runtime.watch.watching` adds its recorder to ``recorders``."""
    hub = _Hub([*recorders, *watchers(platform)])
    running = _start(programs)
    results: dict[str, Any] = {}
    steps = 0
    supervisor_seen = 0
    for _ in range(max_steps):
        requests: dict[str, ActuatorRequest] = {}
        for name, entry in list(running.items()):
            try:
                requests[name] = entry.generator.send(observation)
            except StopIteration as stop:
                results[name] = stop.value
                del running[name]
                if supervisor is not None:
                    supervisor.finished(name, stop.value)
            finally:
                hub.events(entry.new_events(), name)
        if supervisor is not None:
            replacement = supervisor.between(
                observation, {n: e.program for n, e in running.items()}
            )
            hub.events(supervisor.events[supervisor_seen:], None)
            supervisor_seen = len(supervisor.events)
            if replacement is not None:
                for entry in running.values():
                    entry.generator.close()
                running = _start(replacement)
                continue
        if not running and steps >= min_steps:
            break
        live_requests = {n: r for n, r in requests.items() if n in running}
        heights, records = mix(live_requests, observation, compensator)
        commands = command_vector(platform, heights)
        with deferred():  # a stop signal waits until the applied period is recorded
            observation = platform.apply(commands)
            steps += 1
            hub.step(StepRecord(observation, commands, live_requests, records))
    unfinished = list(running)
    for entry in running.values():
        entry.generator.close()
        hub.events(entry.new_events(), entry.program.name)
    return Episode(results, observation, steps, unfinished)

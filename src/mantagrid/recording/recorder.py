"""What the episode loop hands on after every control step, and who takes it.

The loop (:func:`mantagrid.runtime.loop.run_episode`) calls every :class:`Recorder` with a
:class:`StepRecord` after each control period and with each :class:`~mantagrid.events.Event`
exactly once: a program's events as the program emits them, a platform's events as part of
the step that reported them (:attr:`StepRecord.observation`). Recorders implemented here:

- :class:`RunRecorder`: a run folder's trajectory and event log;
- :class:`MemoryRecorder`: keeps everything in lists (tests, probes, small jobs).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

from mantagrid.control.arbiter import ActuatorRequest, ArbitrationRecord
from mantagrid.events import Event
from mantagrid.platform.base import FloatArray, Observation
from mantagrid.recording.folder import RunFolder


@dataclass(frozen=True)
class StepRecord:
    """One control period as the loop ran it."""

    observation: Observation
    """What the platform returned at the end of the period (with its events)."""
    commanded: FloatArray
    """The command vector sent to the platform, before clamping (metres, one per actuator)."""
    requests: Mapping[str, ActuatorRequest] = field(default_factory=dict)
    """Every running program's request this period, by program name."""
    arbitrations: Sequence[ArbitrationRecord] = ()
    """How contested actuators were decided."""


class Recorder(Protocol):
    """Takes the loop's steps and events."""

    def record_step(self, step: StepRecord) -> None: ...

    def record_event(self, event: Event, source: str | None) -> None:
        """A program's event; ``source`` is the program's name (None for the loop itself)."""


class RunRecorder:
    """Writes the loop's steps into a run folder: one trajectory row per step, the
    platform's and the programs' events and every arbitration into ``events.jsonl``."""

    def __init__(self, folder: RunFolder, *, name_sources: bool = False) -> None:
        self.folder = folder
        self.name_sources = name_sources
        """Prefix program events' messages with the program's name and add ``object`` (runs
        of several objects)."""

    def record_step(self, step: StepRecord) -> None:
        obs = step.observation
        self.folder.trajectory.append(obs, step.commanded)
        for event in obs.events:
            self.folder.events.write_event(event)
        for record in step.arbitrations:
            self.folder.events.write(
                "arbitration",
                f"A{record.actuator}: {record.winner} over {', '.join(record.losers)}",
                time_s=obs.time_s,
                data=record.to_dict(),
            )

    def record_event(self, event: Event, source: str | None) -> None:
        if self.name_sources and source is not None:
            self.folder.events.write(
                event.kind,
                f"{source}: {event.message}",
                time_s=event.time_s,
                data={"object": source, **event.data},
            )
        else:
            self.folder.events.write_event(event)


@dataclass
class MemoryRecorder:
    """Keeps every step and event in memory."""

    steps: list[StepRecord] = field(default_factory=list)
    events: list[tuple[str | None, Event]] = field(default_factory=list)

    def record_step(self, step: StepRecord) -> None:
        self.steps.append(step)

    def record_event(self, event: Event, source: str | None) -> None:
        self.events.append((source, event))

    @property
    def observations(self) -> list[Observation]:
        return [s.observation for s in self.steps]

    def platform_events(self) -> list[Event]:
        return [e for s in self.steps for e in s.observation.events]

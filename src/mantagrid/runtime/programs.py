"""Programs: what the episode loop runs, one control step at a time.

A program is a generator: at every control step it yields the actuator heights it wants
(an :class:`~mantagrid.control.arbiter.ActuatorRequest`) and receives the next
:class:`~mantagrid.platform.base.Observation`; when it returns, its return value is its
result. It never touches the platform. The loop first advances a program to its first
yield (that request is not applied) and then sends it every observation.

Anything with a ``name``, an ``events`` list and a ``run()`` generator is a program
(:class:`Program`); :class:`GeneratorProgram` makes one of a bare generator.
"""

from __future__ import annotations

from collections.abc import Generator, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

from mantagrid.control.arbiter import ActuatorRequest, Role
from mantagrid.events import Event
from mantagrid.platform.base import Observation

ProgramGenerator = Generator[ActuatorRequest, Observation, Any]

PHASE_ROLES: Mapping[str, Role] = {
    "pass": "passing",
    "catch": "passing",
    "position": "positioning",
    "centre": "positioning",
    "refine": "positioning",
    "settle": "hold",
    "hold": "hold",
    "compensation": "compensation",
}
"""The arbiter's priority class of each phase a program can be in."""


def request(
    writer: str, phase: str, heights: Mapping[int, float], module: int = 0
) -> ActuatorRequest:
    """A program's request for one step: ``heights`` while in ``phase`` (on ``module``)."""
    return ActuatorRequest(writer, PHASE_ROLES[phase], module, dict(heights), phase)


class Program(Protocol):
    """What the episode loop runs."""

    @property
    def name(self) -> str:
        """Unique within an episode: the writer of its requests, the source of its events."""

    @property
    def events(self) -> list[Event]:
        """Events so far, appended as they happen (the loop reads the new ones each step)."""

    def run(self) -> ProgramGenerator: ...


@dataclass
class GeneratorProgram:
    """A program made of a generator (one that emits no events of its own)."""

    name: str
    generator: ProgramGenerator
    events: list[Event] = field(default_factory=list)

    def run(self) -> ProgramGenerator:
        return self.generator

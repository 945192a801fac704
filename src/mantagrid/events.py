"""Events: something a backend detected or a program did, at a time (pure data).

One class for both: a platform's events (a clamp, an object lost, a tracking dropout) arrive
in :attr:`Observation.events <mantagrid.platform.base.Observation.events>`; a program's (a
pass started, a retry, a hand-over) in its ``events`` list. The episode loop hands each one
to the recorders exactly once.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Event:
    """One event: when, what kind, a one-line message and structured data."""

    time_s: float
    kind: str
    message: str
    data: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"time_s": self.time_s, "kind": self.kind, "message": self.message, **self.data}

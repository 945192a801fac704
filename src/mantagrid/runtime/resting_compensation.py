"""The compensation of resting objects during a multi-object run's passes."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mantagrid.control.arbiter import ActuatorRequest
from mantagrid.control.compensation import Compensation
from mantagrid.platform.base import Observation

if TYPE_CHECKING:
    from mantagrid.runtime.parallel import ParallelSupervisor


@dataclass
class RestingObjectsCompensation:
    """While an object is being passed, the free actuators of the modules where other
    objects rest (waiting for the barrier, finished or parked) are set by ``strategy``
    (a loop :class:`~mantagrid.runtime.loop.Compensator`)."""

    strategy: Compensation
    supervisor: ParallelSupervisor
    stroke_m: tuple[float, float]

    def writes(
        self,
        requests: Mapping[str, ActuatorRequest],
        heights: Mapping[int, float],
        observation: Observation,
    ) -> list[ActuatorRequest]:
        layout = self.supervisor.layout
        passing = [r for r in requests.values() if r.heights and r.role == "passing"]
        if not passing or self.strategy.name == "none":
            return []
        active: set[int] = set()
        commands: dict[int, float] = {}
        for write in passing:
            commands.update(write.heights)
            for module in range(layout.n_modules):
                if set(layout.actuators_of(module)) <= set(write.heights):
                    active.add(module)
        touched = {n for m in active for n in layout.neighbours(m)} - active
        passive: set[int] = set()
        for name in self.supervisor.resting(requests):
            pose = observation.objects.get(name)
            here = layout.module_at(*pose.xy) if pose is not None and pose.valid else None
            if here is not None and here in touched:
                passive.add(here)
        if not passive:
            return []
        out_heights = self.strategy.compensate(
            layout,
            sorted(active),
            commands,
            passive=sorted(passive),
            stroke_m=self.stroke_m,
            occupied=sorted(passive),
        )
        out = []
        for module in sorted(passive):
            own = {a: h for a, h in out_heights.items() if a in layout.actuators_of(module)}
            if own:
                out.append(
                    ActuatorRequest("compensation", "compensation", module, own, "compensation")
                )
        return out

"""Dead actuators: which no longer move, where they are stuck, and what that rules out.

A dead actuator is one that stays where it stopped, as a failed stepper does. Everything
the controllers need to know about it is here, as pure geometry on the :class:`Layout`
(no MuJoCo, no hardware):

* **Passing.** A pass from ``src`` to ``dst`` raises and lowers six actuators (the paper's
  Algorithm 1: ``control.passing.actuators_to_raise``). With one of them dead the slope is
  not the one the pass is made of, so that pass is ruled out: :meth:`pass_blockers` names the
  dead actuators in its way, and the planner routes around (``planning.routes``).
* **Positioning.** The position controller tilts a plane through a module's four corners.
  With one dead corner the plane is fitted through the stuck corner and the three live ones
  follow it (a plane through a given point with a given normal is unique), so the module
  can still be positioned. With two or more dead corners only tilts about the line through
  them remain: :meth:`can_position` is False and a task ending there fails with the outcome
  ``actuator_dead``, naming them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from mantagrid.control.passing import PassDirection, actuators_to_raise
from mantagrid.errors import ConfigError, LayoutError
from mantagrid.layout import Layout


def actuator_name(actuator: int) -> str:
    return f"A{actuator}"


def actuator_names(actuators: Iterable[int]) -> str:
    """``A4, A11``."""
    return ", ".join(actuator_name(a) for a in actuators)


def parse_actuators(text: str, layout: Layout) -> tuple[int, ...]:
    """``A4,A11`` (or ``4,11``) as actuator ids of ``layout``; ConfigError naming the bad one."""
    out: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        try:
            actuator = int(part.lstrip("Aa"))
        except ValueError:
            raise ConfigError(
                f"bad actuator {part!r}: expected ids such as A4,A11 (or 4,11)"
            ) from None
        if not 0 <= actuator < layout.n_actuators:
            raise ConfigError(
                f"actuator {part} does not exist: a {layout.grid} grid has actuators "
                f"A0..A{layout.n_actuators - 1}"
            )
        if actuator not in out:
            out.append(actuator)
    if not out:
        raise ConfigError(f"no actuator in {text!r}: expected ids such as A4,A11")
    return tuple(out)


@dataclass(frozen=True)
class DeadActuators:
    """The dead actuators of a layout and the height each is stuck at (m from rest)."""

    layout: Layout
    stuck_m: Mapping[int, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for actuator, height in self.stuck_m.items():
            if not 0 <= actuator < self.layout.n_actuators:
                raise LayoutError(
                    f"actuator {actuator} does not exist on the {self.layout.grid} grid"
                )
            if height != height:  # NaN
                raise ConfigError(f"dead actuator A{actuator}: its stuck height is NaN")

    @classmethod
    def at_rest(cls, layout: Layout, actuators: Iterable[int]) -> DeadActuators:
        """``actuators`` dead at their rest height."""
        return cls(layout, {a: 0.0 for a in actuators})

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(sorted(self.stuck_m))

    def __bool__(self) -> bool:
        return bool(self.stuck_m)

    def is_dead(self, actuator: int) -> bool:
        return actuator in self.stuck_m

    def corners(self, module: int) -> tuple[int, ...]:
        """The dead corners of ``module``."""
        return tuple(a for a in self.layout.actuators_of(module) if a in self.stuck_m)

    def can_position(self, module: int) -> bool:
        """At most one dead corner: a plane of any tilt still fits the live ones."""
        return len(self.corners(module)) <= 1

    def pass_blockers(
        self, src: int, dst: int, direction: PassDirection = "center"
    ) -> tuple[int, ...]:
        """The dead actuators a pass from ``src`` to ``dst`` would raise or lower."""
        acts = actuators_to_raise(self.layout, src, dst, direction)
        return tuple(sorted(a for a in (*acts.raised, *acts.lowered) if a in self.stuck_m))

    def can_pass(self, src: int, dst: int, direction: PassDirection = "center") -> bool:
        return not self.pass_blockers(src, dst, direction)

    def describe(self) -> str:
        """``A4 (stuck at +0.000 m), A11 (stuck at -0.050 m)``."""
        return ", ".join(f"A{a} (stuck at {self.stuck_m[a]:+.3f} m)" for a in self.ids)

"""How the viewer looks: colours, and the events panel's lines. Plain data, no viser."""

from __future__ import annotations

from mantagrid.events import Event

SHEET_COLOUR = (120, 170, 220)
POST_COLOUR = (110, 110, 120)
COMMAND_COLOUR = (240, 140, 30)
BOUNDARY_COLOUR = (40, 40, 40)
TARGET_COLOUR = (220, 30, 60)
ROUTE_COLOUR = (60, 160, 60)
OBJECT_COLOURS = (
    (230, 80, 50),
    (240, 190, 50),
    (80, 170, 80),
    (150, 90, 200),
    (40, 150, 210),
    (230, 120, 180),
    (140, 100, 60),
)


def object_colour(index: int) -> tuple[int, int, int]:
    """The colour of the ``index``-th object (the same in its trail)."""
    return OBJECT_COLOURS[index % len(OBJECT_COLOURS)]


def event_mark(event: Event) -> str:
    """One line of the events panel: time, kind, message."""
    return f"t={event.time_s:7.2f} s · **{event.kind}** · {event.message}"

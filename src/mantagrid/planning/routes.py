"""Single-object module routes: the shortest 4-connected path between two modules.

A route is the list of modules an object visits, both ends included; consecutive modules
are edge neighbours. This is the paper's ``FindPath`` for one object with nothing in the
way. The multi-object planner answers the same question for many objects at once.
"""

from __future__ import annotations

import itertools
from collections import deque
from typing import Literal, Protocol

from mantagrid.dead_actuators import DeadActuators, actuator_names
from mantagrid.errors import LayoutError, RouteBlockedError
from mantagrid.layout import Layout

AxisOrder = Literal["cols-first", "rows-first"]


class ModuleRouter(Protocol):
    """Anything that turns (start module, target module) into a module route."""

    def route(self, layout: Layout, start: int, target: int) -> list[int]:
        """The modules to visit from ``start`` to ``target``, both included."""
        ...


def manhattan_route(
    layout: Layout, start: int, target: int, order: AxisOrder = "cols-first"
) -> list[int]:
    """A shortest 4-connected route: first along one axis, then along the other.

    ``order`` says which axis is travelled first (columns = along x, rows = along y).
    The route has ``|Δrow| + |Δcol| + 1`` modules.
    """
    for module in (start, target):
        if not 0 <= module < layout.n_modules:
            raise LayoutError(
                f"module {module} does not exist: a {layout.rows}x{layout.cols} grid has "
                f"modules 0..{layout.n_modules - 1}"
            )
    row, col = divmod(start, layout.cols)
    target_row, target_col = divmod(target, layout.cols)
    route = [start]

    def walk_cols() -> None:
        nonlocal col
        while col != target_col:
            col += 1 if target_col > col else -1
            route.append(row * layout.cols + col)

    def walk_rows() -> None:
        nonlocal row
        while row != target_row:
            row += 1 if target_row > row else -1
            route.append(row * layout.cols + col)

    if order == "cols-first":
        walk_cols()
        walk_rows()
    else:
        walk_rows()
        walk_cols()
    return route


class ManhattanRouter:
    """The default :class:`ModuleRouter`: :func:`manhattan_route` with a fixed axis order."""

    def __init__(self, order: AxisOrder = "cols-first") -> None:
        self.order: AxisOrder = order

    def route(self, layout: Layout, start: int, target: int) -> list[int]:
        return manhattan_route(layout, start, target, self.order)


class AvoidingRouter:
    """Shortest routes that use only the passes the dead actuators leave possible.

    A hop ``src -> dst`` is allowed when no actuator that pass raises or lowers is dead
    (:meth:`~mantagrid.dead_actuators.DeadActuators.pass_blockers`). Among the shortest
    allowed routes it returns the Manhattan route (``order``) when that one is allowed, so
    with no dead actuator it is exactly :class:`ManhattanRouter`. Raises
    :class:`~mantagrid.errors.RouteBlockedError` naming the dead actuators when no route is
    left.
    """

    def __init__(self, dead: DeadActuators, order: AxisOrder = "cols-first") -> None:
        self.dead = dead
        self.order: AxisOrder = order

    def route(self, layout: Layout, start: int, target: int) -> list[int]:
        manhattan = manhattan_route(layout, start, target, self.order)
        if all(self.dead.can_pass(a, b) for a, b in itertools.pairwise(manhattan)):
            return manhattan
        previous: dict[int, int | None] = {start: None}
        frontier = deque([start])
        while frontier:
            module = frontier.popleft()
            if module == target:
                break
            for neighbour in layout.edge_neighbours(module):
                if neighbour not in previous and self.dead.can_pass(module, neighbour):
                    previous[neighbour] = module
                    frontier.append(neighbour)
        if target not in previous:
            raise RouteBlockedError(
                f"no route from M{start} to M{target}: every one needs a pass that moves a "
                f"dead actuator ({actuator_names(self.dead.ids)})"
            )
        route = [target]
        while (back := previous[route[-1]]) is not None:
            route.append(back)
        return route[::-1]

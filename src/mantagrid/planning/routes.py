"""Single-object module routes: the shortest 4-connected path between two modules.

A route is the list of modules an object visits, both ends included; consecutive modules
are edge neighbours. This is the paper's ``FindPath`` for one object with nothing in the
way. The multi-object planner answers the same question for many objects at once.
"""

from __future__ import annotations

from typing import Literal, Protocol

from mantagrid.errors import LayoutError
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

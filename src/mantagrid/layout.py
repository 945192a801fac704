"""Pure grid topology of a modular soft manipulation surface.

A platform of ``rows x cols`` modules stands on a ``(rows+1) x (cols+1)`` grid of vertical
actuators spaced ``pitch_m`` apart; neighbouring modules share the actuators on their common
boundary.

Numbering (the paper's, generalised): actuators and modules are numbered row-major from the
top-left corner of the top view. For 2x2::

    A0 --- A1 --- A2          +y
    |  M0  |  M1  |            ^
    A3 --- A4 --- A5           |
    |  M2  |  M3  |            +--> +x
    A6 --- A7 --- A8

Axes: the origin is the centre of the platform, ``+x`` points right (increasing column) and
``+y`` points up in the top view (towards row 0); ``+z`` is up. Units are metres.

Module of a point (boundary rule): column ``c`` covers ``x`` in ``[x_left, x_right)`` and row
``r`` covers ``y`` in ``(y_bottom, y_top]``; the outermost edges of the workspace belong to
the module beside them. So a point on an interior boundary belongs to the module on its
right (x) and above it (y). :meth:`Layout.module_at` returns ``None`` for a point outside
the workspace, :meth:`Layout.module_of` raises :class:`~mantagrid.errors.PointOutsideError`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from mantagrid.errors import GridSpecError, LayoutError, PointOutsideError

MAX_GRID_SIDE = 64
"""Largest number of modules along one side that a layout accepts."""

DEFAULT_PITCH_M = 0.5

_GRID_RE = re.compile(r"^\s*(\d+)\s*[xX×]\s*(\d+)\s*$")


def parse_grid(text: str) -> tuple[int, int]:
    """Parse ``"RxC"`` (for instance ``"2x2"`` or ``"3X4"``) into ``(rows, cols)``."""
    match = _GRID_RE.match(text)
    if match is None:
        raise GridSpecError(
            f"bad grid {text!r}: expected ROWSxCOLS with positive integers, for example 2x2"
        )
    rows, cols = int(match.group(1)), int(match.group(2))
    _check_side(rows, "rows")
    _check_side(cols, "cols")
    return rows, cols


def _check_side(value: int, what: str) -> None:
    if not 1 <= value <= MAX_GRID_SIDE:
        raise GridSpecError(
            f"bad grid: {what}={value}; each side must have 1 to {MAX_GRID_SIDE} modules"
        )


@dataclass(frozen=True)
class Layout:
    """The topology and geometry of a grid of ``rows x cols`` modules."""

    rows: int
    cols: int
    pitch_m: float = DEFAULT_PITCH_M

    def __post_init__(self) -> None:
        if not isinstance(self.rows, int) or not isinstance(self.cols, int):
            raise GridSpecError("bad grid: rows and cols must be integers")
        _check_side(self.rows, "rows")
        _check_side(self.cols, "cols")
        if not (math.isfinite(self.pitch_m) and 0.05 <= self.pitch_m <= 5.0):
            raise GridSpecError(f"bad pitch {self.pitch_m!r} m: allowed 0.05 to 5.0 m")

    @classmethod
    def from_grid(cls, text: str, pitch_m: float = DEFAULT_PITCH_M) -> Layout:
        """Build a layout from a ``"RxC"`` string."""
        rows, cols = parse_grid(text)
        return cls(rows, cols, pitch_m)

    # ----------------------------------------------------------------- counts and sizes
    @property
    def grid(self) -> str:
        return f"{self.rows}x{self.cols}"

    @property
    def n_modules(self) -> int:
        return self.rows * self.cols

    @property
    def n_actuators(self) -> int:
        return (self.rows + 1) * (self.cols + 1)

    @property
    def width_m(self) -> float:
        """Workspace extent along x (between the outermost actuators)."""
        return self.cols * self.pitch_m

    @property
    def height_m(self) -> float:
        """Workspace extent along y (between the outermost actuators)."""
        return self.rows * self.pitch_m

    @property
    def x_min(self) -> float:
        return -self.width_m / 2

    @property
    def y_max(self) -> float:
        return self.height_m / 2

    # ----------------------------------------------------------------- id checks
    def _check_module(self, module: int) -> int:
        if not isinstance(module, (int, np.integer)) or not 0 <= module < self.n_modules:
            raise LayoutError(
                f"no module {module!r} on a {self.grid} grid: modules are 0..{self.n_modules - 1}"
            )
        return int(module)

    def _check_actuator(self, actuator: int) -> int:
        if not isinstance(actuator, (int, np.integer)) or not 0 <= actuator < self.n_actuators:
            raise LayoutError(
                f"no actuator {actuator!r} on a {self.grid} grid: "
                f"actuators are 0..{self.n_actuators - 1}"
            )
        return int(actuator)

    # ----------------------------------------------------------------- indices
    def module_rc(self, module: int) -> tuple[int, int]:
        """(row, column) of a module."""
        m = self._check_module(module)
        return divmod(m, self.cols)

    def module_id(self, row: int, col: int) -> int:
        if not (0 <= row < self.rows and 0 <= col < self.cols):
            raise LayoutError(f"no module at row {row}, column {col} on a {self.grid} grid")
        return row * self.cols + col

    def actuator_rc(self, actuator: int) -> tuple[int, int]:
        """(row, column) of an actuator on the (rows+1) x (cols+1) actuator grid."""
        a = self._check_actuator(actuator)
        return divmod(a, self.cols + 1)

    def actuator_id(self, row: int, col: int) -> int:
        if not (0 <= row <= self.rows and 0 <= col <= self.cols):
            raise LayoutError(f"no actuator at row {row}, column {col} on a {self.grid} grid")
        return row * (self.cols + 1) + col

    # ----------------------------------------------------------------- membership
    def actuators_of(self, module: int) -> tuple[int, int, int, int]:
        """The four corner actuators: (top-left, top-right, bottom-left, bottom-right)."""
        r, c = self.module_rc(module)
        top_left = self.actuator_id(r, c)
        bottom_left = self.actuator_id(r + 1, c)
        return (top_left, top_left + 1, bottom_left, bottom_left + 1)

    def modules_of_actuator(self, actuator: int) -> tuple[int, ...]:
        """Modules that an actuator holds up (1 at a corner, 2 on an edge, 4 inside)."""
        ar, ac = self.actuator_rc(actuator)
        found = []
        for r in (ar - 1, ar):
            for c in (ac - 1, ac):
                if 0 <= r < self.rows and 0 <= c < self.cols:
                    found.append(r * self.cols + c)
        return tuple(found)

    def shared_actuators(self, module_a: int, module_b: int) -> tuple[int, ...]:
        """Actuators common to two different modules (2 if edge-adjacent, 1 if diagonal)."""
        if self._check_module(module_a) == self._check_module(module_b):
            raise LayoutError(f"shared_actuators needs two different modules, got {module_a} twice")
        return tuple(sorted(set(self.actuators_of(module_a)) & set(self.actuators_of(module_b))))

    def exclusive_actuators(self, module: int, neighbour: int) -> tuple[int, ...]:
        """Actuators of ``module`` not shared with ``neighbour``."""
        shared = set(self.shared_actuators(module, neighbour))
        return tuple(a for a in self.actuators_of(module) if a not in shared)

    # ----------------------------------------------------------------- neighbourhood
    def edge_neighbours(self, module: int) -> tuple[int, ...]:
        """Modules sharing an edge (two actuators), in the order up, left, right, down."""
        r, c = self.module_rc(module)
        steps = ((-1, 0), (0, -1), (0, 1), (1, 0))
        return tuple(
            (r + dr) * self.cols + (c + dc)
            for dr, dc in steps
            if 0 <= r + dr < self.rows and 0 <= c + dc < self.cols
        )

    def diagonal_neighbours(self, module: int) -> tuple[int, ...]:
        """Modules sharing only a corner (one actuator)."""
        r, c = self.module_rc(module)
        steps = ((-1, -1), (-1, 1), (1, -1), (1, 1))
        return tuple(
            (r + dr) * self.cols + (c + dc)
            for dr, dc in steps
            if 0 <= r + dr < self.rows and 0 <= c + dc < self.cols
        )

    def neighbours(self, module: int) -> tuple[int, ...]:
        """All modules sharing at least one actuator, sorted."""
        return tuple(sorted(self.edge_neighbours(module) + self.diagonal_neighbours(module)))

    def are_edge_adjacent(self, module_a: int, module_b: int) -> bool:
        return self._check_module(module_b) in self.edge_neighbours(module_a)

    def direction(self, module_from: int, module_to: int) -> tuple[int, int]:
        """Unit step (dx, dy) in platform axes from a module to an edge-adjacent neighbour."""
        if not self.are_edge_adjacent(module_from, module_to):
            raise LayoutError(f"modules {module_from} and {module_to} are not edge-adjacent")
        r0, c0 = self.module_rc(module_from)
        r1, c1 = self.module_rc(module_to)
        return (c1 - c0, r0 - r1)

    # ----------------------------------------------------------------- geometry
    def actuator_xy(self, actuator: int) -> tuple[float, float]:
        r, c = self.actuator_rc(actuator)
        return (self.x_min + c * self.pitch_m, self.y_max - r * self.pitch_m)

    def module_center(self, module: int) -> tuple[float, float]:
        r, c = self.module_rc(module)
        return (
            self.x_min + (c + 0.5) * self.pitch_m,
            self.y_max - (r + 0.5) * self.pitch_m,
        )

    @cached_property
    def actuator_positions(self) -> np.ndarray:
        """Array (n_actuators, 2) of actuator xy, read-only."""
        arr = np.array([self.actuator_xy(a) for a in range(self.n_actuators)], dtype=float)
        arr.setflags(write=False)
        return arr

    @cached_property
    def module_centers(self) -> np.ndarray:
        """Array (n_modules, 2) of module-centre xy, read-only."""
        arr = np.array([self.module_center(m) for m in range(self.n_modules)], dtype=float)
        arr.setflags(write=False)
        return arr

    def contains(self, x: float, y: float) -> bool:
        """True if (x, y) lies in the workspace (edges included)."""
        half_w, half_h = self.width_m / 2, self.height_m / 2
        return bool(-half_w <= x <= half_w and -half_h <= y <= half_h)

    def module_at(self, x: float, y: float) -> int | None:
        """The module containing (x, y) by the boundary rule above, or None outside."""
        if not (math.isfinite(x) and math.isfinite(y)) or not self.contains(x, y):
            return None
        col = min(int(math.floor((x - self.x_min) / self.pitch_m)), self.cols - 1)
        row = min(int(math.floor((self.y_max - y) / self.pitch_m)), self.rows - 1)
        # x belongs to [left, right): a point on a column boundary goes to the right, even
        # when rounding put it a hair to the left
        if col + 1 < self.cols and math.isclose(
            self.x_min + (col + 1) * self.pitch_m, x, abs_tol=1e-12
        ):
            col += 1
        # y belongs to (bottom, top]: a point exactly on a row boundary goes to the row above
        if row > 0 and math.isclose(self.y_max - row * self.pitch_m, y, abs_tol=1e-12):
            row -= 1
        return row * self.cols + col

    def module_of(self, x: float, y: float) -> int:
        """Like :meth:`module_at` but raises for a point outside the workspace."""
        module = self.module_at(x, y)
        if module is None:
            half_w, half_h = self.width_m / 2, self.height_m / 2
            raise PointOutsideError(
                f"point ({x:g}, {y:g}) m is outside the {self.grid} workspace: "
                f"x must be in [{-half_w:g}, {half_w:g}], y in [{-half_h:g}, {half_h:g}]"
            )
        return module

    def to_module_frame(self, module: int, x: float, y: float) -> tuple[float, float]:
        """Coordinates of (x, y) relative to a module's centre (same axes)."""
        cx, cy = self.module_center(module)
        return (x - cx, y - cy)

    # ----------------------------------------------------------------- export
    def to_dict(self) -> dict[str, object]:
        """The JSON shape printed by ``mantagrid layout --json``."""
        return {
            "rows": self.rows,
            "cols": self.cols,
            "pitch_m": self.pitch_m,
            "actuators": [
                {"id": a, "x": x, "y": y}
                for a, (x, y) in enumerate(self.actuator_xy(a) for a in range(self.n_actuators))
            ],
            "modules": [
                {
                    "id": m,
                    "actuators": list(self.actuators_of(m)),
                    "center": list(self.module_center(m)),
                }
                for m in range(self.n_modules)
            ],
        }

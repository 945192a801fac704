"""The draped sheet as a surface computed from the actuator heights.

Each module (corners at actuator tops) is the bilinear patch through its four corner heights
minus a sag field. The sag field is a Coons patch of the module's four boundary curves plus
an interior bump:

    S(u, v) = (1 - v) s_top e(u) + v s_bottom e(u) + (1 - u) s_left e(v) + u s_right e(v)
              + s_interior b(u) b(v)

with ``u, v`` in [0, 1] across the module, ``e(t) = (4 t (1 - t))^p_edge`` and
``b(t) = (4 t (1 - t))^p_interior``. Every term vanishes at the corners, so the surface
passes through every actuator top; a boundary's sag depends only on that boundary's two
actuators, so two neighbours compute the same curve on their shared boundary and the surface
is continuous there; and raising a shared actuator moves the bilinear patches of every module
that has it as a corner, which is the shared-actuator coupling. Each sag shrinks as its chord
stretches (``exp(-stretch_gain * strain)``), as the elastic sheet tightens when tilted; a
boundary's strain is blended (``cross_stretch``) with the mean strain of the modules beside
it, because the sheet's tension spreads across it.

Beyond the outer actuators the sheet's margin hangs down: the height at the nearest point of
the actuator grid minus ``margin_droop`` times the distance outwards; past the margin there
is no sheet. Heights are relative to the actuators' rest height, positive up, on the sheet's
mid-surface (objects rest ``contact_offset_m`` above it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mantagrid.errors import PlatformError
from mantagrid.layout import Layout
from mantagrid.surface.params import SurfaceParams

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def _profile_and_slope(t: FloatArray, exponent: float) -> tuple[FloatArray, FloatArray]:
    """(4 t (1 - t))^exponent and its derivative in t."""
    base = 4.0 * t * (1.0 - t)
    slope = 4.0 - 8.0 * t
    if exponent == 1.0:
        return base, slope
    safe = np.maximum(base, 1e-12)
    value = safe**exponent
    return value, exponent * value / safe * slope


class SurfaceShape:
    """Heights of the sheet of one layout for given actuator heights (vectorised)."""

    def __init__(self, layout: Layout, params: SurfaceParams) -> None:
        self.layout = layout
        self.params = params
        rows, cols = layout.rows, layout.cols
        outer_h = np.zeros((rows + 1, cols), dtype=bool)
        outer_h[[0, rows], :] = True
        outer_v = np.zeros((rows, cols + 1), dtype=bool)
        outer_v[:, [0, cols]] = True
        self._base_h = np.where(outer_h, params.outer_edge_sag_m, params.inner_edge_sag_m)
        self._base_v = np.where(outer_v, params.outer_edge_sag_m, params.inner_edge_sag_m)
        # averaging operators: a boundary's mean over the (one or two) modules beside it
        mean_h = np.zeros(((rows + 1) * cols, rows * cols))
        mean_v = np.zeros((rows * (cols + 1), rows * cols))
        for r in range(rows):
            for c in range(cols):
                m = r * cols + c
                mean_h[r * cols + c, m] = mean_h[(r + 1) * cols + c, m] = 1.0
                mean_v[r * (cols + 1) + c, m] = mean_v[r * (cols + 1) + c + 1, m] = 1.0
        self._mean_h = mean_h / mean_h.sum(axis=1, keepdims=True)
        self._mean_v = mean_v / mean_v.sum(axis=1, keepdims=True)
        self._level_sag = (
            0.0
            if params.slack_ratio is None
            else float(catenary_mid_sag(layout.pitch_m, params.slack_ratio * layout.pitch_m, 0.0))
        )
        self._catenary_table = (
            None
            if params.slack_ratio is None
            else catenary_sag_table(layout.pitch_m, params.slack_ratio * layout.pitch_m)
        )

    # ------------------------------------------------------------------ sags
    def corner_grid(self, actuator_heights: ArrayLike) -> FloatArray:
        """Actuator heights as the (rows + 1, cols + 1) grid (row 0 at the top, +y)."""
        h = np.asarray(actuator_heights, dtype=float).reshape(-1)
        if h.shape != (self.layout.n_actuators,):
            raise PlatformError(
                f"expected {self.layout.n_actuators} actuator heights for the "
                f"{self.layout.grid} grid, got {h.size}"
            )
        return h.reshape(self.layout.rows + 1, self.layout.cols + 1)

    def sags(self, actuator_heights: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(horizontal boundary sags (rows+1, cols), vertical (rows, cols+1), interior
        (rows, cols)) for these actuator heights."""
        return self._sags_of(self.corner_grid(actuator_heights))

    def sags_batch(self, actuator_heights: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`sags` of each row of a (k, actuators) array, as (k, ...) arrays."""
        h = np.asarray(actuator_heights, dtype=float)
        if h.ndim != 2 or h.shape[1] != self.layout.n_actuators:
            raise PlatformError(
                f"expected (k, {self.layout.n_actuators}) actuator heights for the "
                f"{self.layout.grid} grid, got shape {h.shape}"
            )
        return self._sags_of(h.reshape(-1, self.layout.rows + 1, self.layout.cols + 1))

    def _sags_of(self, grid: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The sags of a (..., rows + 1, cols + 1) grid of heights."""
        if self.params.slack_ratio is not None:
            return self._catenary_sags(grid)
        inv_pitch = 1.0 / self.layout.pitch_m
        gain = self.params.stretch_gain
        dh = (grid[..., :, 1:] - grid[..., :, :-1]) * inv_pitch  # along x: (rows+1, cols)
        dv = (grid[..., 1:, :] - grid[..., :-1, :]) * inv_pitch  # along y: (rows, cols+1)
        strain_h = np.sqrt(1.0 + dh * dh) - 1.0
        strain_v = np.sqrt(1.0 + dv * dv) - 1.0
        diag_a = grid[..., 1:, 1:] - grid[..., :-1, :-1]
        diag_b = grid[..., 1:, :-1] - grid[..., :-1, 1:]
        half_inv = 0.5 * inv_pitch * inv_pitch
        strain_d = (
            0.5
            * (
                np.sqrt(1.0 + diag_a * diag_a * half_inv)
                + np.sqrt(1.0 + diag_b * diag_b * half_inv)
            )
            - 1.0
        )
        strain_m = (
            strain_h[..., :-1, :]
            + strain_h[..., 1:, :]
            + strain_v[..., :, :-1]
            + strain_v[..., :, 1:]
            + 2 * strain_d
        ) * (1.0 / 6.0)
        # the sheet's tension spreads: a boundary also tightens with its modules' stretch
        w = self.params.cross_stretch
        flat_m = strain_m.reshape(*strain_m.shape[:-2], -1)
        strain_h = (1 - w) * strain_h + w * (flat_m @ self._mean_h.T).reshape(strain_h.shape)
        strain_v = (1 - w) * strain_v + w * (flat_m @ self._mean_v.T).reshape(strain_v.shape)
        sag_h = self._base_h * np.exp(-gain * strain_h)
        sag_v = self._base_v * np.exp(-gain * strain_v)
        sag_i = self.params.interior_sag_m * np.exp(-gain * strain_m)
        return sag_h, sag_v, sag_i

    def _catenary_sags(self, grid: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The sags of a draped sheet (``slack_ratio`` set) for a (..., rows + 1, cols + 1)
        grid of heights: each boundary's catenary depth below its chord at mid-span; the
        interior bump scaled by the mean of its module's four boundaries' depth relative to
        level."""
        assert self._catenary_table is not None
        rises, depths = self._catenary_table
        # the depth depends on the rise alone and not on its sign: one interpolation in the
        # table of catenary_mid_sag (within 1e-7 m of it; a test checks)
        sag_h = np.interp(np.abs(grid[..., :, 1:] - grid[..., :, :-1]), rises, depths)
        sag_v = np.interp(np.abs(grid[..., 1:, :] - grid[..., :-1, :]), rises, depths)
        level = self._level_sag
        shrink = (
            sag_h[..., :-1, :] + sag_h[..., 1:, :] + sag_v[..., :, :-1] + sag_v[..., :, 1:]
        ) * (0.25 / level if level > 0.0 else 0.0)
        return sag_h, sag_v, self.params.interior_sag_m * shrink

    # ------------------------------------------------------------------ heights
    def height(
        self, x: ArrayLike, y: ArrayLike, actuator_heights: ArrayLike
    ) -> tuple[FloatArray, BoolArray]:
        """Mid-surface height at the points (x, y) and whether the sheet is there."""
        z, _, _, on_sheet = self.height_and_gradient(x, y, actuator_heights)
        return z, on_sheet

    def height_and_gradient(
        self,
        x: ArrayLike,
        y: ArrayLike,
        actuator_heights: ArrayLike,
        sags: tuple[FloatArray, FloatArray, FloatArray] | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray]:
        """Height, dz/dx, dz/dy (analytic) and the on-sheet mask at the points (x, y).

        ``sags`` may pass :meth:`sags` of the same heights, computed once for many calls.
        """
        grid = self.corner_grid(actuator_heights)
        if sags is None:
            sags = self.sags(grid)
        z, grad_x, grad_y, on_sheet = self._evaluate(
            np.asarray(x, dtype=float), np.asarray(y, dtype=float), grid.reshape(-1), sags
        )
        return z, grad_x, grad_y, on_sheet

    def contact_planes(
        self,
        x: FloatArray,
        y: FloatArray,
        actuator_heights: FloatArray,
        sags: tuple[FloatArray, FloatArray, FloatArray],
        actuator_rates: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray, FloatArray]:
        """What the surface backend needs every physics step: height, gradient, on-sheet
        mask and the surface's vertical velocity (the actuators' rates interpolated over
        the module, without the sags' slow change), in one pass."""
        z, gx, gy, on_sheet, rise = self._evaluate(
            x, y, actuator_heights.reshape(-1), sags, actuator_rates.reshape(-1)
        )
        return z, gx, gy, on_sheet, rise

    def _cell(
        self, x: FloatArray, y: FloatArray
    ) -> tuple[NDArray[np.int_], NDArray[np.int_], FloatArray, FloatArray, FloatArray, FloatArray]:
        """(column, row, u, v) of each point's module (clamped to the grid) and the grid
        coordinates (gc, gr) before clamping."""
        layout = self.layout
        pitch = layout.pitch_m
        gc = (x - layout.x_min) / pitch
        gr = (layout.y_max - y) / pitch
        gc_in = np.minimum(np.maximum(gc, 0.0), float(layout.cols))
        gr_in = np.minimum(np.maximum(gr, 0.0), float(layout.rows))
        c = np.minimum(gc_in.astype(int), layout.cols - 1)
        r = np.minimum(gr_in.astype(int), layout.rows - 1)
        return c, r, gc_in - c, gr_in - r, gc - gc_in, gr - gr_in

    def sample(self, xs: ArrayLike, ys: ArrayLike, actuator_heights: ArrayLike) -> FloatArray:
        """Heights on the grid of points xs × ys, shape (len(ys), len(xs)); NaN off the sheet."""
        gx, gy = np.meshgrid(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float))
        z, on_sheet = self.height(gx, gy, actuator_heights)
        return np.where(on_sheet, z, np.nan)

    def _evaluate(
        self,
        x: FloatArray,
        y: FloatArray,
        heights: FloatArray,
        sags: tuple[FloatArray, FloatArray, FloatArray],
        rates: FloatArray | None = None,
    ) -> Any:
        """(z, dz/dx, dz/dy, on_sheet) and, when ``rates`` are given, the interpolated
        rate as a fifth array."""
        pitch = self.layout.pitch_m
        cols = self.layout.cols
        c, r, u, v, beyond_c, beyond_r = self._cell(x, y)
        corner = r * (cols + 1) + c
        h00 = heights[corner]
        h10 = heights[corner + 1]
        h01 = heights[corner + cols + 1]
        h11 = heights[corner + cols + 2]
        w00 = (1 - u) * (1 - v)
        w10 = u * (1 - v)
        w01 = (1 - u) * v
        w11 = u * v
        twist = h00 - h10 - h01 + h11
        plane = w00 * h00 + w10 * h10 + w01 * h01 + w11 * h11
        dplane_du = (h10 - h00) + twist * v
        dplane_dv = (h01 - h00) + twist * u
        module = r * cols + c
        left = corner  # r * (cols + 1) + c: the module's left boundary in sag_v
        sag, dsag_du, dsag_dv = self._sag(sags, module, left, u, v)
        z = plane - sag
        grad_x = (dplane_du - dsag_du) * (1.0 / pitch)
        grad_y = (dsag_dv - dplane_dv) * (1.0 / pitch)
        z, grad_x, grad_y, on_sheet = self.apply_margin(
            z, grad_x, grad_y, beyond_c * pitch, beyond_r * pitch
        )
        result = (
            np.asarray(z, dtype=float),
            np.asarray(grad_x, dtype=float),
            np.asarray(grad_y, dtype=float),
            np.asarray(on_sheet, dtype=bool),
        )
        if rates is None:
            return result
        rise = (
            w00 * rates[corner]
            + w10 * rates[corner + 1]
            + w01 * rates[corner + cols + 1]
            + w11 * rates[corner + cols + 2]
        )
        return (*result, np.asarray(rise, dtype=float))

    def _sag(
        self,
        sags: tuple[FloatArray, FloatArray, FloatArray],
        module: NDArray[np.int_],
        left: NDArray[np.int_],
        u: FloatArray,
        v: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The sag field (the Coons patch of the boundary sags plus the interior bump) at
        (u, v) of each point's module, and its derivatives in u and v."""
        params = self.params
        cols = self.layout.cols
        sag_h, sag_v, sag_i = (part.reshape(-1) for part in sags)
        s_top = sag_h[module]
        s_bottom = sag_h[module + cols]
        s_left = sag_v[left]
        s_right = sag_v[left + 1]
        eu, deu = _profile_and_slope(u, params.edge_profile_exponent)
        ev, dev = _profile_and_slope(v, params.edge_profile_exponent)
        along_u = s_top + (s_bottom - s_top) * v  # sag of the boundary curves blended in v
        along_v = s_left + (s_right - s_left) * u
        sag = along_u * eu + along_v * ev
        dsag_du = along_u * deu + (s_right - s_left) * ev
        dsag_dv = (s_bottom - s_top) * eu + along_v * dev
        if params.interior_sag_m != 0.0:
            s_in = sag_i[module]
            if params.interior_profile_exponent == params.edge_profile_exponent:
                bu, dbu, bv, dbv = eu, deu, ev, dev
            else:
                bu, dbu = _profile_and_slope(u, params.interior_profile_exponent)
                bv, dbv = _profile_and_slope(v, params.interior_profile_exponent)
            sag = sag + s_in * bu * bv
            dsag_du = dsag_du + s_in * dbu * bv
            dsag_dv = dsag_dv + s_in * bu * dbv
        return sag, dsag_du, dsag_dv

    def apply_margin(
        self,
        z: FloatArray,
        grad_x: FloatArray,
        grad_y: FloatArray,
        out_x: FloatArray,
        out_y: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray]:
        """Height, gradient and on-sheet mask with the hanging margin applied to the points
        ``out_x``, ``out_y`` metres beyond the actuator grid (zero for points over it)."""
        if not (out_x.any() or out_y.any()):
            return z, grad_x, grad_y, np.ones(np.shape(z), dtype=bool)
        # the hanging margin: droop with the distance outwards, no slope along the
        # boundary from the clamped patch (u or v is constant there)
        params = self.params
        outside = np.hypot(out_x, out_y)
        safe = np.where(outside > 0.0, outside, 1.0)
        droop = params.margin_droop
        z = z - droop * outside
        grad_x = np.where(out_x == 0.0, grad_x, 0.0) - droop * out_x / safe
        grad_y = np.where(out_y == 0.0, grad_y, 0.0) + droop * out_y / safe
        reach = params.margin_m + 1e-9
        on_sheet = (np.abs(out_x) <= reach) & (np.abs(out_y) <= reach)
        return z, grad_x, grad_y, on_sheet

    # ------------------------------------------------------------------ one point at a time
    def contact_planes_few(
        self,
        x: FloatArray,
        y: FloatArray,
        actuator_heights: FloatArray,
        sags: tuple[FloatArray, FloatArray, FloatArray],
        actuator_rates: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray, FloatArray]:
        """:meth:`contact_planes` for a handful of points in plain Python floats: numpy's
        per-call cost dominates for a few objects (tests check both give the same)."""
        heights = actuator_heights.reshape(-1).tolist()
        rates = actuator_rates.reshape(-1).tolist()
        sag_h, sag_v, sag_i = (part.reshape(-1).tolist() for part in sags)
        rows = [
            self._point(px, py, heights, sag_h, sag_v, sag_i, rates)
            for px, py in zip(x.tolist(), y.tolist(), strict=True)
        ]
        z, gx, gy, on_sheet, rise = (np.array(column) for column in zip(*rows, strict=True))
        return z, gx, gy, on_sheet.astype(bool), rise

    def _point(
        self,
        x: float,
        y: float,
        heights: list[float],
        sag_h: list[float],
        sag_v: list[float],
        sag_i: list[float],
        rates: list[float],
    ) -> tuple[float, float, float, bool, float]:
        layout = self.layout
        params = self.params
        pitch = layout.pitch_m
        cols, rows = layout.cols, layout.rows
        gc = (x - layout.x_min) / pitch
        gr = (layout.y_max - y) / pitch
        gc_in = min(max(gc, 0.0), float(cols))
        gr_in = min(max(gr, 0.0), float(rows))
        c = min(int(gc_in), cols - 1)
        r = min(int(gr_in), rows - 1)
        u = gc_in - c
        v = gr_in - r
        corner = r * (cols + 1) + c
        h00, h10 = heights[corner], heights[corner + 1]
        h01, h11 = heights[corner + cols + 1], heights[corner + cols + 2]
        twist = h00 - h10 - h01 + h11
        plane = h00 + (h10 - h00) * u + (h01 - h00) * v + twist * u * v
        dplane_du = (h10 - h00) + twist * v
        dplane_dv = (h01 - h00) + twist * u
        module = r * cols + c
        s_top, s_bottom = sag_h[module], sag_h[module + cols]
        left = corner
        s_left, s_right = sag_v[left], sag_v[left + 1]
        eu, deu = _scalar_profile(u, params.edge_profile_exponent)
        ev, dev = _scalar_profile(v, params.edge_profile_exponent)
        along_u = s_top + (s_bottom - s_top) * v
        along_v = s_left + (s_right - s_left) * u
        sag = along_u * eu + along_v * ev
        dsag_du = along_u * deu + (s_right - s_left) * ev
        dsag_dv = (s_bottom - s_top) * eu + along_v * dev
        if params.interior_sag_m != 0.0:
            s_in = sag_i[module]
            bu, dbu = _scalar_profile(u, params.interior_profile_exponent)
            bv, dbv = _scalar_profile(v, params.interior_profile_exponent)
            sag += s_in * bu * bv
            dsag_du += s_in * dbu * bv
            dsag_dv += s_in * bu * dbv
        z = plane - sag
        grad_x = (dplane_du - dsag_du) / pitch
        grad_y = (dsag_dv - dplane_dv) / pitch
        out_x = (gc - gc_in) * pitch
        out_y = (gr - gr_in) * pitch
        on_sheet = True
        if out_x != 0.0 or out_y != 0.0:
            outside = math.hypot(out_x, out_y)
            droop = params.margin_droop
            z -= droop * outside
            grad_x = (grad_x if out_x == 0.0 else 0.0) - droop * out_x / outside
            grad_y = (grad_y if out_y == 0.0 else 0.0) + droop * out_y / outside
            reach = params.margin_m + 1e-9
            on_sheet = abs(out_x) <= reach and abs(out_y) <= reach
        rise = (
            (1 - u) * (1 - v) * rates[corner]
            + u * (1 - v) * rates[corner + 1]
            + (1 - u) * v * rates[corner + cols + 1]
            + u * v * rates[corner + cols + 2]
        )
        return z, grad_x, grad_y, on_sheet, rise


def _scalar_profile(t: float, exponent: float) -> tuple[float, float]:
    base = 4.0 * t * (1.0 - t)
    slope = 4.0 - 8.0 * t
    if exponent == 1.0:
        return base, slope
    safe = max(base, 1e-12)
    value = safe**exponent
    return value, exponent * value / safe * slope


def catenary_mid_sag(span_m: float, cloth_m: float, rise_m: ArrayLike) -> FloatArray:
    """How far below its chord, at mid-span, a cable of length ``cloth_m`` hangs between two
    points ``span_m`` apart horizontally and ``rise_m`` apart vertically (either sign):
    the catenary ``a cosh((s - s0) / a) + C`` through both points. Zero where the cloth is
    too short to sag (taut).

    The parameter ``a`` solves ``2 a sinh(span / 2a) = sqrt(cloth^2 - rise^2)`` (Newton's
    method on ``x = span / 2a``, from the series start ``x = sqrt(6 (r - 1))``); then
    ``sinh(m) = -rise / (2 a sinh x)`` places the lowest point, and the curve at mid-span is
    ``a (cosh m - cosh(m - x))`` below the first point.
    """
    rise = np.asarray(rise_m, dtype=float)
    ratio = np.sqrt(np.maximum(cloth_m * cloth_m - rise * rise, 0.0)) / span_m
    slack = ratio > 1.0 + 1e-12
    r = np.where(slack, ratio, 1.0 + 1e-6)
    x = np.sqrt(6.0 * (r - 1.0))
    for _ in range(8):  # sinh(x) - r x = 0, convex and increasing beyond its root
        x = x - (np.sinh(x) - r * x) / (np.cosh(x) - r)
    a = span_m / (2.0 * x)
    m = np.arcsinh(-rise / (2.0 * a * np.sinh(x)))
    sag = -0.5 * rise - a * (np.cosh(m) - np.cosh(m - x))
    return np.where(slack, sag, 0.0)


CATENARY_TABLE_POINTS = 4097


def catenary_sag_table(span_m: float, cloth_m: float) -> tuple[FloatArray, FloatArray]:
    """:func:`catenary_mid_sag` tabulated over the rise, from level to where the cable goes
    taut (``sqrt(cloth^2 - span^2)``; beyond it the depth is 0, as the table's last entry),
    on points crowded towards that end, where the depth falls steeply."""
    taut_rise = math.sqrt(max(cloth_m * cloth_m - span_m * span_m, 0.0))
    # s in [0, 1] -> rise = taut_rise * (1 - (1 - s)^2): spacing shrinks towards the end
    s = np.linspace(0.0, 1.0, CATENARY_TABLE_POINTS)
    rises = taut_rise * (1.0 - (1.0 - s) ** 2)
    depths = catenary_mid_sag(span_m, cloth_m, rises)
    depths[-1] = 0.0
    return rises, depths

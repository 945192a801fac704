"""The surface as one biquadratic polynomial per module, for evaluation in few numpy calls.

With parabolic profiles (``edge_profile_exponent == interior_profile_exponent == 1``, the
shipped parameters) every term of :class:`~mantagrid.surface.shape.SurfaceShape`'s module
patch is a polynomial of degree at most 2 in each of the module's coordinates ``u, v``:

    z(u, v) = sum_{a, b in 0..2} C[a, b] u^a v^b

The bilinear patch gives ``C[0..1, 0..1]``; a boundary sag ``s e(t)`` with
``e(t) = 4t - 4t^2`` adds ``-4s`` to the linear and ``+4s`` to the quadratic coefficient of
its direction, blended in the other coordinate; the interior bump ``s e(u) e(v)`` adds
``-16 s`` times ``uv - u^2 v - u v^2 + u^2 v^2``. The coefficients of all modules come from
the actuator heights and the sags in a handful of array operations, and a point is then one
gather and one contraction, with its two slopes from the same contraction. Tests check that
this gives what :meth:`SurfaceShape.height_and_gradient` gives.

Because the coefficients are linear in the heights and the sags, the coefficients of any
point of a straight path in height space are the linear blend of those at its ends, which
the surface backend uses for all the physics steps of one control period at once.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from mantagrid.errors import PlatformError
from mantagrid.surface.shape import BoolArray, FloatArray, SurfaceShape


def supports_polynomial(shape: SurfaceShape) -> bool:
    """Whether the shape's profiles are parabolas, so that the polynomial form is exact."""
    params = shape.params
    return params.edge_profile_exponent == 1.0 and params.interior_profile_exponent == 1.0


def patch_coefficients(
    shape: SurfaceShape,
    actuator_heights: FloatArray,
    sags: tuple[FloatArray, FloatArray, FloatArray],
) -> FloatArray:
    """(modules, 3, 3) coefficients ``C[m, a, b]`` of ``u^a v^b`` (module order r * cols + c);
    for (k, actuators) heights and (k, ...) sags (:meth:`SurfaceShape.sags_batch`),
    (k, modules, 3, 3)."""
    if not supports_polynomial(shape):
        raise PlatformError(
            "the polynomial surface needs parabolic profiles (both profile exponents 1)"
        )
    layout = shape.layout
    heights = np.asarray(actuator_heights, dtype=float)
    if heights.ndim == 1:
        grid = shape.corner_grid(heights)
    else:
        grid = heights.reshape(-1, layout.rows + 1, layout.cols + 1)
    h00 = grid[..., :-1, :-1]
    h10 = grid[..., :-1, 1:]
    h01 = grid[..., 1:, :-1]
    h11 = grid[..., 1:, 1:]
    sag_h, sag_v, sag_i = sags
    s_top, s_bottom = sag_h[..., :-1, :], sag_h[..., 1:, :]
    s_left, s_right = sag_v[..., :, :-1], sag_v[..., :, 1:]
    top_bottom = s_bottom - s_top
    left_right = s_right - s_left
    coeffs = np.empty((*h00.shape, 3, 3))
    coeffs[..., 0, 0] = h00
    coeffs[..., 1, 0] = h10 - h00 - 4.0 * s_top
    coeffs[..., 0, 1] = h01 - h00 - 4.0 * s_left
    coeffs[..., 2, 0] = 4.0 * s_top
    coeffs[..., 0, 2] = 4.0 * s_left
    coeffs[..., 1, 1] = h00 - h10 - h01 + h11 - 4.0 * (top_bottom + left_right) - 16.0 * sag_i
    coeffs[..., 2, 1] = 4.0 * top_bottom + 16.0 * sag_i
    coeffs[..., 1, 2] = 4.0 * left_right + 16.0 * sag_i
    coeffs[..., 2, 2] = -16.0 * sag_i
    return coeffs.reshape(*grid.shape[:-2], -1, 3, 3)


def patch_values(
    shape: SurfaceShape,
    coeffs: FloatArray,
    x: FloatArray,
    y: FloatArray,
    block: NDArray[np.int_] | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The polynomials of the points' modules, evaluated: (values, out_x, out_y).

    ``coeffs`` is (modules, channels, 3, 3): several coefficient sets per module (for
    instance a surface and its change), evaluated at once. ``values`` is
    (channels, 3, points) with ``[c, 0]`` the values, ``[c, 1]`` their derivatives in
    ``u`` and ``[c, 2]`` in ``v`` (``u`` grows with x, ``v`` against y, both over one
    pitch). Points beyond the actuator grid are evaluated at the nearest grid
    point; ``out_x``, ``out_y`` say how far beyond they are (metres, 0 inside), for
    :meth:`SurfaceShape.apply_margin`. With ``block`` (each point's block, for instance the physics
    step it belongs to), ``coeffs`` is (blocks, modules, channels, 3, 3).
    """
    layout = shape.layout
    pitch = layout.pitch_m
    cols = layout.cols
    gc = (x - layout.x_min) * (1.0 / pitch)
    gr = (layout.y_max - y) * (1.0 / pitch)
    gc_in = np.minimum(np.maximum(gc, 0.0), float(cols))  # np.clip, without its wrapper
    gr_in = np.minimum(np.maximum(gr, 0.0), float(layout.rows))
    c = np.minimum(gc_in.astype(np.int_), cols - 1)
    r = np.minimum(gr_in.astype(np.int_), layout.rows - 1)
    u = gc_in - c
    v = gr_in - r
    n = u.size
    module = r * cols + c
    if block is not None:
        module = module + block * coeffs.shape[1]
        coeffs = coeffs.reshape(-1, *coeffs.shape[2:])
    channels = coeffs.shape[1]
    # [a, b, channel, point]: the coefficient of u^a v^b of each point's module (the rows of
    # the points' modules gathered, then put in that order: no copy of the whole table)
    near = np.ascontiguousarray(np.take(coeffs, module, axis=0).transpose(2, 3, 1, 0))
    # Horner's rule, in v first: D_a = C[a,0] + v (C[a,1] + v C[a,2]) and its slope in v,
    # then the value, its slope in u and in v from D_0 + u (D_1 + u D_2)
    d = near[:, 0] + v * (near[:, 1] + v * near[:, 2])  # (3, channels, n)
    dv = near[:, 1] + (2.0 * v) * near[:, 2]
    values = np.empty((channels, 3, n))
    values[:, 0] = d[0] + u * (d[1] + u * d[2])
    values[:, 1] = d[1] + (2.0 * u) * d[2]
    values[:, 2] = dv[0] + u * (dv[1] + u * dv[2])
    return values, (gc - gc_in) * pitch, (gr - gr_in) * pitch


def evaluate_patches(
    shape: SurfaceShape, coeffs: FloatArray, x: FloatArray, y: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray]:
    """Height, dz/dx, dz/dy and the on-sheet mask at the points (x, y) (1-d arrays), from
    the (modules, 3, 3) coefficients of :func:`patch_coefficients`, with the hanging
    margin beyond the actuator grid as :class:`SurfaceShape` gives it."""
    values, out_x, out_y = patch_values(shape, coeffs[:, None], x, y)
    inv_pitch = 1.0 / shape.layout.pitch_m
    return shape.apply_margin(
        values[0, 0],
        values[0, 1] * inv_pitch,
        values[0, 2] * -inv_pitch,
        out_x,
        out_y,
    )

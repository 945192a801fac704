"""The draped cloth's sideways motion: where its material goes when the actuators move.

A height field only tilts. A slack cloth pinned at the actuator tops also slides: raising an
actuator draws cloth towards it, and an object lying on that cloth goes with it. Measured on
the fitted draped fabric (2x2, 8 cells per module; ``docs/surface.md``), raising A0 by 0.1 m
moves the cloth at M0's centre 23 mm straight towards A0 and at the neighbouring modules'
centres about 3 mm; raising both ends of a shared boundary moves the cloth at both its
modules' centres 40 mm towards it. That is about linear in the rise, and it follows the
heights within a control period or two.

The model: the cloth at a point ``p`` moves, per metre of actuator ``a``'s rise, by

    w_a(p) = gain * exp(-|a - p| / length) * (a - p) / |a - p|

towards the actuator, and the actuators' effects add: the cloth's velocity at ``p`` is
``sum_a rate_a * w_a(p)``. ``gain`` and ``length`` are fitted to the fabric's vertices
(:func:`fit_carry`). Pure numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mantagrid.layout import Layout

FloatArray = NDArray[np.float64]
NEAR_ACTUATOR_M = 1e-6
"""Closer than this to an actuator the direction is undefined: no motion (the cloth is
pinned there)."""


def carry_directions(layout: Layout, x: ArrayLike, y: ArrayLike, length_m: float) -> FloatArray:
    """(points, actuators, 2): ``exp(-r / length) * (a - p) / r`` for every point and
    actuator (the motion per metre of rise, without the gain)."""
    px = np.asarray(x, dtype=np.float64).reshape(-1)
    py = np.asarray(y, dtype=np.float64).reshape(-1)
    actuators = np.asarray(layout.actuator_positions, dtype=np.float64)
    dx = actuators[None, :, 0] - px[:, None]
    dy = actuators[None, :, 1] - py[:, None]
    r = np.sqrt(dx * dx + dy * dy)
    pinned = r < NEAR_ACTUATOR_M
    scale = np.where(pinned, 0.0, np.exp(-r / length_m) / np.maximum(r, NEAR_ACTUATOR_M))
    return np.stack([dx * scale, dy * scale], axis=-1)


def cloth_velocity(
    layout: Layout,
    gain: float,
    length_m: float,
    x: ArrayLike,
    y: ArrayLike,
    rates: ArrayLike,
) -> FloatArray:
    """(points, 2) horizontal velocity of the cloth at the points for actuator ``rates``
    (m/s); ``rates`` may be (actuators,) or (points, actuators), one row per point."""
    weights = carry_directions(layout, x, y, length_m)
    r = np.asarray(rates, dtype=np.float64)
    velocity: FloatArray = gain * (
        np.einsum("paj,a->pj", weights, r) if r.ndim == 1 else np.einsum("paj,pa->pj", weights, r)
    )
    return velocity


@dataclass(frozen=True)
class CarrySample:
    """One held configuration of the fabric: the actuator heights (relative to level),
    where cloth points were at level, and how far each moved (both (n, 2), metres)."""

    heights: FloatArray
    level_xy: FloatArray
    displacement: FloatArray
    label: str = ""


@dataclass(frozen=True)
class CarryFit:
    gain: float
    length_m: float
    rmse_m: float
    """RMSE of the predicted displacements (per vertex, both components)."""
    still_rmse_m: float
    """RMSE of the measured displacements themselves (the model 'nothing moves')."""


def fit_carry(
    layout: Layout,
    samples: Sequence[CarrySample],
    lengths_m: Sequence[float] = tuple(np.round(np.arange(0.05, 0.805, 0.025), 3)),
) -> CarryFit:
    """Least squares for the gain at each decay length on the grid, the best length kept.

    The displacement is linear in the gain, so for each length the gain is the projection
    of the measured displacements on the predicted ones."""
    if not samples:
        raise ValueError("fit_carry needs at least one sample")
    measured = np.concatenate([s.displacement.reshape(-1) for s in samples])
    best: CarryFit | None = None
    for length in lengths_m:
        unit = np.concatenate(
            [predicted_displacement(layout, 1.0, length, s).reshape(-1) for s in samples]
        )
        denominator = float(unit @ unit)
        gain = max(0.0, float(unit @ measured) / denominator) if denominator > 0 else 0.0
        rmse = float(np.sqrt(np.mean((measured - gain * unit) ** 2)))
        if best is None or rmse < best.rmse_m:
            best = CarryFit(gain, float(length), rmse, 0.0)
    assert best is not None
    still = float(np.sqrt(np.mean(measured**2)))
    return CarryFit(best.gain, best.length_m, best.rmse_m, still)


def predicted_displacement(
    layout: Layout, gain: float, length_m: float, sample: CarrySample
) -> FloatArray:
    """(n, 2): where the model moves the sample's cloth points for its heights."""
    x, y = sample.level_xy[:, 0], sample.level_xy[:, 1]
    moved: FloatArray = gain * np.einsum(
        "paj,a->pj", carry_directions(layout, x, y, length_m), sample.heights
    )
    return moved


def carry_rmse(layout: Layout, fit: CarryFit, sample: CarrySample) -> float:
    """RMSE of the fitted model's displacements on one sample (for instance a held-out one)."""
    error = sample.displacement - predicted_displacement(layout, fit.gain, fit.length_m, sample)
    return float(np.sqrt(np.mean(error**2)))

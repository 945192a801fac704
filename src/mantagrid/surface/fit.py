"""Fit the surface model's shape parameters to measured sheet shapes (pure numpy).

A sample is one static configuration: the actuator heights and points measured on the sheet
(for instance the fabric simulation's vertices after it settled). For fixed profile
exponents, stretch gain and cross-stretch share, the model is linear in the three sags and
so those come from least squares (the margin is not fitted: points outside the
actuator grid are not expected); the others from a grid search. The
result is the parameter set with the smallest height RMSE over all points.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.surface.params import SurfaceParams
from mantagrid.surface.shape import SurfaceShape

FloatArray = NDArray[np.float64]

_LINEAR = ("inner_edge_sag_m", "outer_edge_sag_m", "interior_sag_m")
_DRAPED_LINEAR = ("interior_sag_m",)
"""With ``slack_ratio`` set the boundaries hang as catenaries of the sheet's cloth (not
fitted); only the interior bump is, of either sign."""


@dataclass(frozen=True)
class ShapeSample:
    """Actuator heights (relative to rest) and (k, 3) sheet points (z relative to rest)."""

    actuator_heights: FloatArray
    points: FloatArray
    label: str = ""
    weight: float = 1.0
    """Relative weight of this sample's points in the fit."""


@dataclass(frozen=True)
class ShapeSearch:
    """The grid searched for the parameters that enter non-linearly."""

    edge_profile_exponent: Sequence[float] = (1.0,)
    interior_profile_exponent: Sequence[float] = (1.0,)
    """Parabolic profiles by default: the surface backend's fast stepping needs them
    (:mod:`mantagrid.surface.polynomial`), and on the taut 2x2 fabric exponents from 0.25 to
    1 fit its shapes no better (6.37 mm either way)."""
    stretch_gain: Sequence[float] = (0.0, 10.0, 20.0, 40.0, 60.0, 90.0, 130.0, 200.0, 300.0)
    cross_stretch: Sequence[float] = (0.0, 0.5, 1.0)
    slack_ratio: Sequence[float | None] = (None,)
    """None: the taut sheet's fitted edge sags; a ratio: the draped sheet's catenaries."""

    @classmethod
    def draped(cls, slack_ratio: float) -> ShapeSearch:
        """The search for a draped sheet of this slack: parabolic profiles (the fast
        polynomial form), the catenaries of its cloth; only the interior is fitted."""
        return cls((1.0,), (1.0,), (0.0,), (0.0,), (slack_ratio,))


@dataclass(frozen=True)
class ShapeFit:
    params: SurfaceParams
    rmse_m: float
    """Height RMSE (weighted by the samples' weights) of the fitted surface."""
    plane_rmse_m: float
    """The same for the bilinear patches alone (no sag): what the sag model explains."""
    per_sample_rmse_m: dict[str, float] = field(default_factory=dict)


def _heights(layout: Layout, params: SurfaceParams, sample: ShapeSample) -> FloatArray:
    shape = SurfaceShape(layout, params)
    z, _ = shape.height(sample.points[:, 0], sample.points[:, 1], sample.actuator_heights)
    return z


def fit_shape(
    layout: Layout,
    samples: Sequence[ShapeSample],
    base: SurfaceParams | None = None,
    search: ShapeSearch | None = None,
) -> ShapeFit:
    """The best parameters for ``samples``; other fields are kept from ``base``."""
    if not samples:
        raise ConfigError("fitting the surface needs at least one shape sample")
    base = base or SurfaceParams()
    search = search or ShapeSearch()
    measured = np.concatenate([s.points[:, 2] for s in samples])
    root_w = np.sqrt(np.concatenate([np.full(s.points.shape[0], s.weight) for s in samples]))
    root_w = root_w / np.sqrt(np.mean(root_w**2))
    zero: dict[str, float] = {name: 0.0 for name in _LINEAR}
    best: tuple[float, SurfaceParams] | None = None
    plane_rmse = float("nan")
    for edge_p, interior_p, gain, cross, slack in itertools.product(
        search.edge_profile_exponent,
        search.interior_profile_exponent,
        search.stretch_gain,
        search.cross_stretch,
        search.slack_ratio,
    ):
        linear = _LINEAR if slack is None else _DRAPED_LINEAR
        trial = base.model_copy(
            update={
                **zero,
                "edge_profile_exponent": edge_p,
                "interior_profile_exponent": interior_p,
                "stretch_gain": gain,
                "cross_stretch": cross,
                "slack_ratio": slack,
            }
        )
        plane_of = SurfaceParams.model_validate(
            {**trial.model_dump(), "slack_ratio": None}
        )  # the bilinear patches alone
        if not np.isfinite(plane_rmse):
            plane = np.concatenate([_heights(layout, plane_of, s) for s in samples])
            plane_rmse = float(np.sqrt(np.mean((root_w * (measured - plane)) ** 2)))
        fixed = np.concatenate([_heights(layout, trial, s) for s in samples])
        columns = []
        for name in linear:
            unit = trial.model_copy(update={name: 1.0})
            columns.append(fixed - np.concatenate([_heights(layout, unit, s) for s in samples]))
        basis = np.stack(columns, axis=1)  # z = fixed - basis @ coefficients
        signed = len(linear) == 1  # the draped interior may be of either sign
        weighted = (basis * root_w[:, None], (fixed - measured) * root_w)
        coefficients = (
            np.linalg.lstsq(*weighted, rcond=None)[0] if signed else _nonnegative_lstsq(*weighted)
        )
        residual = (fixed - basis @ coefficients - measured) * root_w
        rmse = float(np.sqrt(np.mean(residual**2)))
        if best is None or rmse < best[0]:
            fitted = trial.model_copy(
                update={name: float(v) for name, v in zip(linear, coefficients, strict=True)}
            )
            best = (rmse, SurfaceParams.model_validate(fitted.model_dump()))
    assert best is not None
    rmse, params = best
    per_sample = {
        (s.label or str(i)): float(
            np.sqrt(np.mean((_heights(layout, params, s) - s.points[:, 2]) ** 2))
        )
        for i, s in enumerate(samples)
    }
    return ShapeFit(params, rmse, plane_rmse, per_sample)


def _nonnegative_lstsq(basis: FloatArray, target: FloatArray) -> FloatArray:
    """Least squares with the coefficients kept >= 0 (drop negative ones and re-solve)."""
    active = np.ones(basis.shape[1], dtype=bool)
    coefficients = np.zeros(basis.shape[1])
    for _ in range(basis.shape[1]):
        solution, *_ = np.linalg.lstsq(basis[:, active], target, rcond=None)
        coefficients[:] = 0.0
        coefficients[active] = solution
        if np.all(solution >= 0.0):
            break
        active &= coefficients > 0.0
        if not active.any():
            coefficients[:] = 0.0
            break
    return coefficients

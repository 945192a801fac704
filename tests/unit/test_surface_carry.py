"""The draped cloth's sideways motion (surface/carry.py), from first principles: the cloth
moves towards a rising actuator, more near it than far, not at all where it is pinned; the
actuators' effects add; the fit recovers the parameters that made synthetic samples."""

from __future__ import annotations

import numpy as np
import pytest

from mantagrid.layout import Layout
from mantagrid.surface.carry import (
    CarrySample,
    carry_directions,
    carry_rmse,
    cloth_velocity,
    fit_carry,
    predicted_displacement,
)

LAYOUT = Layout(2, 2)


def test_the_cloth_moves_towards_a_rising_actuator_and_less_far_from_it() -> None:
    rates = np.zeros(LAYOUT.n_actuators)
    rates[0] = 0.1  # A0 at (-0.5, 0.5) rising at 0.1 m/s
    points = np.array([[-0.25, 0.25], [0.25, -0.25], [0.0, 0.0]])
    v = cloth_velocity(LAYOUT, 0.3, 0.25, points[:, 0], points[:, 1], rates)
    towards = np.array(LAYOUT.actuator_xy(0)) - points
    for velocity, direction in zip(v, towards, strict=True):
        cosine = velocity @ direction / np.linalg.norm(velocity) / np.linalg.norm(direction)
        assert cosine == pytest.approx(1.0)
    speeds = np.linalg.norm(v, axis=1)
    assert speeds[0] > speeds[2] > speeds[1]  # nearest first
    assert speeds[0] == pytest.approx(0.3 * 0.1 * np.exp(-np.hypot(0.25, 0.25) / 0.25))


def test_the_cloth_is_pinned_at_the_actuators_and_still_when_they_are() -> None:
    xy = np.asarray(LAYOUT.actuator_positions)
    rates = np.random.default_rng(1).uniform(-0.2, 0.2, LAYOUT.n_actuators)
    v = cloth_velocity(LAYOUT, 0.3, 0.25, xy[:, 0], xy[:, 1], np.zeros(LAYOUT.n_actuators))
    assert np.all(v == 0.0)
    directions = carry_directions(LAYOUT, xy[:, 0], xy[:, 1], 0.25)
    assert np.all(directions[np.arange(LAYOUT.n_actuators), np.arange(LAYOUT.n_actuators)] == 0)
    assert np.all(np.isfinite(cloth_velocity(LAYOUT, 0.3, 0.25, xy[:, 0], xy[:, 1], rates)))


def test_the_actuators_effects_add_and_scale_with_the_rate() -> None:
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-0.5, 0.5, 50), rng.uniform(-0.5, 0.5, 50)
    a, b = rng.uniform(-0.1, 0.1, (2, LAYOUT.n_actuators))
    both = cloth_velocity(LAYOUT, 0.2, 0.3, x, y, a + b)
    np.testing.assert_allclose(
        both,
        cloth_velocity(LAYOUT, 0.2, 0.3, x, y, a) + cloth_velocity(LAYOUT, 0.2, 0.3, x, y, b),
        atol=1e-15,
    )
    per_point = cloth_velocity(LAYOUT, 0.2, 0.3, x, y, np.tile(2 * a, (50, 1)))
    np.testing.assert_allclose(per_point, 2 * cloth_velocity(LAYOUT, 0.2, 0.3, x, y, a))


def test_the_fit_recovers_the_parameters_of_synthetic_samples() -> None:
    rng = np.random.default_rng(3)
    samples = []
    for k in range(6):
        heights = rng.uniform(-0.15, 0.15, LAYOUT.n_actuators)
        level = rng.uniform(-0.45, 0.45, (80, 2))
        truth = CarrySample(heights, level, np.zeros((80, 2)), f"s{k}")
        moved = predicted_displacement(LAYOUT, 0.35, 0.3, truth)
        samples.append(CarrySample(heights, level, moved, f"s{k}"))
    fit = fit_carry(LAYOUT, samples, (0.2, 0.25, 0.3, 0.35, 0.4))
    assert fit.length_m == 0.3
    assert fit.gain == pytest.approx(0.35, rel=1e-9)
    assert fit.rmse_m < 1e-12 < fit.still_rmse_m
    assert carry_rmse(LAYOUT, fit, samples[0]) < 1e-12
    with pytest.raises(ValueError, match="at least one sample"):
        fit_carry(LAYOUT, [])

"""Repeatability of passing paths: arc-length resampling and the deviation from the mean."""

from __future__ import annotations

import numpy as np

SAMPLES = 50


def resample(path: np.ndarray, n: int = SAMPLES) -> np.ndarray | None:
    """``n`` points equally spaced in arc length along ``path`` (None if it has no length)."""
    if path.shape[0] < 2:
        return None
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    if s[-1] <= 1e-9:
        return None
    u = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(u, s, path[:, 0]), np.interp(u, s, path[:, 1])])


def positional_deviation(paths: list[np.ndarray]) -> float | None:
    """Mean distance of resampled paths from their point-by-point mean path."""
    sampled = [p for p in (resample(path) for path in paths) if p is not None]
    if len(sampled) < 2:
        return None
    stack = np.stack(sampled)
    centre = stack.mean(axis=0)
    return float(np.linalg.norm(stack - centre, axis=2).mean())

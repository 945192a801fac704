"""The calibration's cloth-motion stage: the draped cloth's sideways motion fitted to the
fabric's held shapes (:mod:`mantagrid.surface.carry`), reported and recorded."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mantagrid.layout import Layout
from mantagrid.surface.carry import CarryFit, CarrySample, carry_rmse, fit_carry

HELD_OUT = "held-out "
"""Shapes (and their cloth-motion samples) so labelled are not fitted, only reported."""
CARRY_LENGTHS_M = tuple(float(v) for v in np.round(np.arange(0.1, 0.501, 0.025), 3))
"""Decay lengths searched for the cloth's sideways motion: up to one pitch of the 2x2
geometry (on 2x2 the fit cannot tell longer ones apart: 13.3 mm at 0.5 m, 12.9 mm at 2 m,
and a longer one would let an actuator far away move the cloth on a large grid)."""


def fit_cloth_motion(
    layout: Layout, samples: Sequence[CarrySample], progress: Callable[[str], None]
) -> CarryFit:
    """The fit on the samples that are not held out, reported through ``progress``."""
    fit = fit_carry(
        layout, [s for s in samples if not s.label.startswith(HELD_OUT)], CARRY_LENGTHS_M
    )
    progress(
        f"cloth's sideways motion: gain {fit.gain:.3f}, length {fit.length_m:.2f} m, "
        f"RMSE {1000 * fit.rmse_m:.1f} mm (nothing moving: {1000 * fit.still_rmse_m:.1f} mm)"
    )
    return fit


def cloth_motion_provenance(
    layout: Layout, fit: CarryFit, samples: Sequence[CarrySample]
) -> dict[str, Any]:
    """What the parameter file's provenance records of the fit (held-out figures included)."""
    held_out = [s for s in samples if s.label.startswith(HELD_OUT)]
    return {
        "rmse_m": round(fit.rmse_m, 5),
        "rmse_nothing_moving_m": round(fit.still_rmse_m, 5),
        "lengths_searched_m": [min(CARRY_LENGTHS_M), max(CARRY_LENGTHS_M)],
        "held_out_rmse_m": {s.label: round(carry_rmse(layout, fit, s), 5) for s in held_out},
        "held_out_rmse_nothing_moving_m": {
            s.label: round(float(np.sqrt(np.mean(s.displacement**2))), 5) for s in held_out
        },
    }

"""First-principles behaviour of the paper's draped sheet (``--fabric draped``), at a coarse
resolution (4 cells per module) to keep the suite fast."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mantagrid.experiments.fabric.measures import response
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig
from mantagrid.platform.fabric.config import DrapedSheet

pytestmark = pytest.mark.sim

COARSE = FabricPlatformConfig(fabric=DrapedSheet.uncalibrated(cells_per_module=4))
"""The paper's own geometry (0.6 m of cloth per 0.5 m module), before the fit."""


def _sphere_on(layout: Layout, module: int = 0) -> tuple[FabricPlatform, str]:
    platform = FabricPlatform(layout, COARSE)
    sphere = get_object("sphere")
    platform.reset(Scene((PlacedObject(sphere, *layout.module_center(module)),)))
    for _ in range(10):
        platform.apply(platform.level())
    return platform, sphere.name


def test_the_bare_sheet_hangs_between_a_chain_and_taut_cloth() -> None:
    """A module's centre hangs deeper than an edge does (a 0.6 m chain over 0.5 m sags
    0.137 m) and no deeper than the cloth allows: 0.6 * sqrt(2) / 2 m of cloth from a corner
    to the centre, 0.5 * sqrt(2) / 2 m apart in the plane."""
    layout = Layout(1, 1)
    platform = FabricPlatform(layout, COARSE)
    platform.reset(Scene(()))
    platform.apply(platform.level())
    sag = platform.limits.rest_height_m - platform.surface_height(0.0, 0.0)
    cloth, span = 0.6 * math.sqrt(2) / 2, 0.5 * math.sqrt(2) / 2
    assert 0.137 < sag <= math.sqrt(cloth**2 - span**2) + 1e-3
    assert platform.describe()["sheet"]["cloth_m"] == [0.6, 0.6]


def test_a_level_draped_sheet_keeps_a_sphere_still() -> None:
    platform, name = _sphere_on(Layout(1, 1))
    settled = platform.true_positions()[name].copy()
    for _ in range(30):
        platform.apply(platform.level())
    assert np.linalg.norm(platform.true_positions()[name][:2] - settled[:2]) < 0.005


@pytest.mark.parametrize("uphill_deg", [0.0, 90.0, 225.0])
def test_a_steep_tilt_sends_the_sphere_downhill(uphill_deg: float) -> None:
    """A plane tilted by atan(0.5) = 27 deg (past the bowl that holds the sphere) sends it
    within 30 deg of straight downhill (the folds of the slack cloth steer it a little)."""
    layout = Layout(1, 1)
    platform, name = _sphere_on(layout)
    uphill = np.array([math.cos(math.radians(uphill_deg)), math.sin(math.radians(uphill_deg))])
    commands = np.array([0.5 * float(uphill @ xy) for xy in layout.actuator_positions])
    start = platform.true_positions()[name][:2].copy()
    for _ in range(8):
        platform.apply(commands)
    moved = platform.true_positions()[name][:2] - start
    assert np.linalg.norm(moved) > 0.03, "the sphere did not roll on a steep tilt"
    assert float(moved @ -uphill) > math.cos(math.radians(30)) * float(np.linalg.norm(moved))


def test_the_draped_sheet_passes_a_neighbours_tilt_on_more_than_the_taut_one() -> None:
    """The paper's sheet lets M0's tilt move a passive puck on M2; the taut one holds it in
    its elastic well (the reason the draped sheet exists)."""
    layout = Layout(2, 2)
    with FabricPlatform(layout, COARSE) as draped:
        on_draped = response(draped, layout, "puck", 0.04)
    with FabricPlatform(layout, FabricPlatformConfig.taut()) as taut:
        on_taut = response(taut, layout, "puck", 0.04)
    assert on_draped["rmse"] > 3 * on_taut["rmse"]
    assert not on_draped["lost"] and not on_draped["left_module"]

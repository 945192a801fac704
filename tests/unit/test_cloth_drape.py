"""The drape of a slack cloth, checked from first principles: an inextensible net hangs from
its attachment points, as low as its lengths allow and no lower, symmetric where the
platform is."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mantagrid.cloth import ClothMesh, DrapeSettings, drape_for
from mantagrid.cloth.cache import drape_key
from mantagrid.layout import Layout

COARSE = DrapeSettings(cells_per_module=4)


@pytest.fixture(scope="module")
def drapes(tmp_path_factory: pytest.TempPathFactory) -> dict[float, np.ndarray]:
    cache = tmp_path_factory.mktemp("drapes")
    return {
        s: drape_for(Layout(2, 2), s, COARSE, cache_dir=cache).positions
        for s in (1.0, 1.1, 1.2, 1.3)
    }


def test_a_cloth_without_slack_stays_flat(drapes: dict[float, np.ndarray]) -> None:
    # flat up to the sag the solver's over-length tolerance allows: a 0.5 m span
    # stretched by 1e-4 sags 0.25 * sqrt(2e-4) = 3.5 mm
    assert np.max(np.abs(drapes[1.0][:, :, 2])) < 4e-3


def test_the_attachment_points_are_the_actuator_tops(drapes: dict[float, np.ndarray]) -> None:
    layout = Layout(2, 2)
    mesh = ClothMesh.for_layout(layout, 4, 1.2)
    flat = drapes[1.2].reshape(-1, 3)
    for a in range(layout.n_actuators):
        v = mesh.actuator_vertex(a)
        assert flat[v] == pytest.approx([*layout.actuator_xy(a), 0.0], abs=1e-12)


def test_no_edge_is_longer_than_the_cloth(drapes: dict[float, np.ndarray]) -> None:
    mesh = ClothMesh.for_layout(Layout(2, 2), 4, 1.2)
    flat, x = mesh.flat_positions(), drapes[1.2].reshape(-1, 3)
    for e in mesh.edge_classes():
        cloth = np.linalg.norm(flat[e[:, 1]] - flat[e[:, 0]], axis=1)
        now = np.linalg.norm(x[e[:, 1]] - x[e[:, 0]], axis=1)
        assert np.all(now <= cloth * (1 + 1e-3))


@pytest.mark.parametrize("slack", [1.1, 1.2, 1.3])
def test_the_sag_is_bounded_by_the_lengths_and_nearly_reaches_it(
    drapes: dict[float, np.ndarray], slack: float
) -> None:
    """A string of length L between points S apart hangs at most sqrt((L/2)^2 - (S/2)^2)
    below them at its middle. The cloth from a corner to a module's centre is the module's
    half diagonal; gravity pulls it close to that bound (the net has no stiffness)."""
    pitch = 0.5
    half_diagonal = math.hypot(pitch, pitch) / 2
    bound = math.sqrt((slack * half_diagonal) ** 2 - half_diagonal**2)
    x = drapes[slack]
    centre_sag = -x[6, 2, 2]  # M2 (bottom-left module) centre on the 4-cell mesh
    assert centre_sag <= bound + 1e-6
    assert centre_sag >= 0.85 * bound
    edge = math.sqrt((slack * pitch / 2) ** 2 - (pitch / 2) ** 2)
    assert -x[4, 2, 2] <= edge + 1e-6  # the inner edge between A3 and A4, at its middle


def test_more_slack_hangs_lower(drapes: dict[float, np.ndarray]) -> None:
    sags = [-drapes[s][6, 2, 2] for s in (1.0, 1.1, 1.2, 1.3)]
    assert sags == sorted(sags) and sags[-1] > sags[1] + 0.05


def test_a_level_platform_drapes_symmetrically(drapes: dict[float, np.ndarray]) -> None:
    x = drapes[1.2]
    np.testing.assert_allclose(x[:, ::-1, 2], x[:, :, 2], atol=2e-3)  # mirror in x
    np.testing.assert_allclose(x[::-1, :, 2], x[:, :, 2], atol=2e-3)  # mirror in y
    np.testing.assert_allclose(x[:, ::-1, 0], -x[:, :, 0], atol=2e-3)


def test_drapes_are_cached_and_reloaded_unchanged(tmp_path: Path) -> None:
    layout = Layout(1, 1)
    first = drape_for(layout, 1.2, COARSE, cache_dir=tmp_path)
    (stored,) = tmp_path.glob("*.npz")
    assert stored.stem == drape_key(layout, 1.2, COARSE)
    again = drape_for(layout, 1.2, COARSE, cache_dir=tmp_path)
    np.testing.assert_array_equal(again.positions, first.positions)
    assert again.mesh == first.mesh
    assert drape_key(layout, 1.25, COARSE) != drape_key(layout, 1.2, COARSE)


@pytest.mark.parametrize("grid", ["1x1", "2x2", "3x3", "1x4", "4x4"])
def test_the_shipped_drapes_match_the_solver_and_hang_from_the_actuators(grid: str) -> None:
    """The package ships the default drape of every grid the suite and experiments use
    (a solver change that misses them would make every first build compute them again)."""
    from mantagrid.cloth.cache import shipped_path
    from mantagrid.cloth.drape import DrapeShape

    layout = Layout.from_grid(grid)
    path = shipped_path(drape_key(layout, 1.2, DrapeSettings(cells_per_module=16)))
    assert path is not None, f"no shipped drape for {grid}"
    shape = DrapeShape.load(path)
    tops = np.array([[*layout.actuator_xy(a), 0.0] for a in range(layout.n_actuators)])
    pinned = shape.resample(16)
    nearest = np.min(np.linalg.norm(pinned[None, :, :] - tops[:, None, :], axis=2), axis=1)
    assert np.max(nearest) < 1e-6  # every actuator top holds a vertex
    assert np.min(pinned[:, 2]) < -0.1  # and the cloth hangs below them

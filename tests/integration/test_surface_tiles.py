"""The surface backend's two ways of placing the contact tiles agree: planned for a whole
control period under the objects' extrapolated positions (the default, fast) and placed
under their actual positions before every physics step (the reference). On a steadily
rising surface an object rides at its resting gap; the tracker takes the same frames."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.surface import SurfaceConfig, SurfacePlatform
from mantagrid.platform.tracking import TrackerConfig
from mantagrid.surface.params import sheet_params

pytestmark = pytest.mark.sim

LAYOUT = Layout(2, 2)
STEP = SurfaceConfig(tile_update="step")


def _tilted(degrees: float, k: int) -> np.ndarray:
    """A tilt along x ramped up over five control periods."""
    x = np.asarray(LAYOUT.actuator_positions)[:, 0]
    return np.tan(np.radians(degrees)) * x * min(1.0, k / 5)


@pytest.mark.parametrize("name", ["sphere", "puck", "cube"])
def test_period_and_step_tiles_send_an_object_down_the_same_tilt(name: str) -> None:
    # both without their treatment of a rising surface (which differs: a lead of the tile
    # against a velocity projection), so that only the tiles' placement differs
    ends = []
    for update in ("period", "step"):
        config = SurfaceConfig(
            tile_update=update, carry_on_rising_surface=False, actuator_max_speed_m_s=None
        )
        platform = SurfacePlatform(LAYOUT, config, sheet_params("taut"))  # objects slide far
        cx, cy = LAYOUT.module_center(1)
        platform.reset(Scene((PlacedObject(get_object(name), cx + 0.1, cy),)))
        start = platform.true_positions()[name].copy()
        for k in range(1, 13):
            platform.apply(_tilted(25.0, k))
        ends.append(platform.true_positions()[name])
    (period, step) = ends
    assert start[0] - step[0] > 0.3, "the reference sends the object downhill"
    assert np.linalg.norm(period[:2] - step[:2]) < 0.01


def _gap_change(config: SurfaceConfig, name: str, speed: float) -> float:
    """Mean change of an object's height above the surface while every actuator rises at
    ``speed`` from the bottom of its stroke (after the first half second of the rise)."""
    platform = SurfacePlatform(LAYOUT, config)
    platform.reset(Scene((PlacedObject(get_object(name), *LAYOUT.module_center(0)),)))
    bottom = -0.18
    for _ in range(15):
        platform.apply(np.full(LAYOUT.n_actuators, bottom))

    def gap() -> float:
        pos = platform.true_positions()[name]
        return float(pos[2] - platform.surface_height(pos[0], pos[1]))

    rest, gaps = gap(), []
    for k in range(1, int(0.36 / (speed * 0.1)) + 1):
        platform.apply(np.full(LAYOUT.n_actuators, bottom + speed * 0.1 * k))
        if k >= 5:
            gaps.append(gap() - rest)
    return float(np.mean(gaps))


@pytest.mark.parametrize("speed", [0.1, 0.3])
@pytest.mark.parametrize("name", ["sphere", "dice"])
def test_an_object_rides_a_steadily_rising_surface_at_its_resting_gap(
    name: str, speed: float
) -> None:
    # the rise at a steady speed, as the lag alone gives it (0.3 m/s is past the default
    # speed limit of the actuators)
    unlimited = SurfaceConfig(actuator_max_speed_m_s=None)
    assert abs(_gap_change(unlimited, name, speed)) < 0.001
    # without the tile's lead the soft contact lets the object sink into the surface
    lagging = unlimited.model_copy(update={"rise_lead_steps": 0.0})
    assert _gap_change(lagging, name, speed) < -0.002


@pytest.mark.parametrize(
    "tracker", [TrackerConfig(), TrackerConfig(noise_std_m=0.001, dropout_probability=0.3)]
)
def test_the_tracker_takes_the_same_frames_either_way(tracker: TrackerConfig) -> None:
    scene = Scene((PlacedObject(get_object("sphere"), *LAYOUT.module_center(0)),), seed=3)
    taken = []
    for update in ("period", "step"):
        platform = SurfacePlatform(LAYOUT, SurfaceConfig(tile_update=update, tracker=tracker))
        platform.reset(scene)
        observations = [platform.apply(platform.level()) for _ in range(7)]
        tracked = platform._tracker
        assert tracked is not None
        stamps = [obs.objects["sphere"].timestamp_s for obs in observations]
        taken.append((tracked.frames_taken, tracked.dropouts, stamps))
    assert taken[0] == taken[1]
    assert taken[0][0] > 7 * 10 - 1  # at least one frame per 10 ms step

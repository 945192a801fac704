"""The surface backend: the Platform contract, first-principles behaviour (a level surface
keeps an object still, a tilt sends it downhill, it falls off past the edge), the shared
actuator coupling, the registry and CLI options, a reach task, and a large scene."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.objects import get_object, with_name
from mantagrid.platform.base import Observation, PlacedObject, Scene
from mantagrid.platform.checks import check_platform, check_platform_factory
from mantagrid.platform.registry import backend_names, create_platform
from mantagrid.platform.surface import SurfaceConfig, SurfacePlatform
from mantagrid.platform.tracking import TrackerConfig
from mantagrid.runtime.reach import ReachTask, run_reach
from mantagrid.runtime.tuning import platform_reach_config
from mantagrid.surface import SurfaceParams, default_params, save_params
from mantagrid.surface.params import load_params, sheet_params

pytestmark = pytest.mark.sim

LAYOUT = Layout(2, 2)
TAUT = sheet_params("taut")
WITHOUT_CLOTH_MOTION = load_params(
    str(resources.files("mantagrid").joinpath("data/surface-draped-2x2.yaml"))
)
"""The taut sheet's surface (the default is the draped sheet's): where a test needs objects
that slide freely down a tilt or past the edge, as on the taut fabric."""
FLAT = TAUT.model_copy(
    update={"inner_edge_sag_m": 0.0, "outer_edge_sag_m": 0.0, "interior_sag_m": 0.0}
)


def _scene(*names: str, module: int = 0) -> Scene:
    return Scene(tuple(PlacedObject(get_object(n), *LAYOUT.module_center(module)) for n in names))


def _kinds(observations: list[Observation]) -> set[str]:
    return {event.kind for obs in observations for event in obs.events}


def test_the_surface_backend_satisfies_the_platform_contract() -> None:
    scene = Scene(
        (
            PlacedObject(get_object("sphere"), -0.25, 0.25),
            PlacedObject(get_object("egg"), 0.25, -0.25, yaw_rad=0.5),
        ),
        seed=4,
    )
    check_platform(SurfacePlatform(LAYOUT), scene)
    check_platform_factory(lambda: SurfacePlatform(LAYOUT), scene)
    noisy = SurfaceConfig(tracker=TrackerConfig(noise_std_m=0.002, dropout_probability=0.3))
    check_platform_factory(lambda: SurfacePlatform(LAYOUT, noisy), scene)
    check_platform_factory(lambda: SurfacePlatform(Layout(1, 3, pitch_m=0.3)), Scene())


@pytest.mark.parametrize("name", ["sphere", "puck", "cube", "egg", "dice", "apple", "cylinder"])
def test_a_level_flat_surface_keeps_an_object_still(name: str) -> None:
    platform = SurfacePlatform(LAYOUT, params=FLAT)
    platform.reset(_scene(name))
    start = platform.true_positions()[name].copy()
    observations = [platform.apply(platform.level()) for _ in range(30)]
    end = platform.true_positions()[name]
    assert np.linalg.norm(end[:2] - start[:2]) < 0.002
    assert not _kinds(observations) & {"object_off_platform", "object_below_fabric"}


@pytest.mark.parametrize("name", ["sphere", "puck"])
def test_with_the_calibrated_sag_an_object_at_the_bottom_of_its_well_stays(name: str) -> None:
    platform = SurfacePlatform(LAYOUT)
    shape = platform.shape
    cx, cy = LAYOUT.module_center(3)
    xs = np.linspace(cx - 0.2, cx + 0.2, 81)
    grid_x, grid_y = np.meshgrid(xs, xs - cx + cy)
    z, _ = shape.height(grid_x, grid_y, np.zeros(9))
    low = np.unravel_index(np.argmin(z), z.shape)
    bottom = (float(grid_x[low]), float(grid_y[low]))
    platform.reset(Scene((PlacedObject(get_object(name), *bottom),)))
    for _ in range(10):
        platform.apply(platform.level())
    settled = platform.true_positions()[name].copy()
    for _ in range(30):
        platform.apply(platform.level())
    assert np.linalg.norm(platform.true_positions()[name][:2] - settled[:2]) < 0.003


# on the draped sheet's surface the fitted sliding friction and damping (the search's
# bounds: 0.8 and 8/s, docs/surface.md) keep the puck and the cube in their well at 20°
@pytest.mark.parametrize(
    "name, sheet", [("sphere", "taut"), ("puck", "taut"), ("cube", "taut"), ("sphere", "draped")]
)
@pytest.mark.parametrize("axis, sign", [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)])
def test_a_tilt_sends_the_object_downhill(name: str, sheet: str, axis: int, sign: float) -> None:
    platform = SurfacePlatform(LAYOUT, params=sheet_params(sheet))
    platform.reset(_scene(name, module=0 if sign > 0 else 3))
    start = platform.true_positions()[name].copy()
    xy = np.asarray(LAYOUT.actuator_positions)
    tilt = -sign * 0.35 * xy[:, axis]  # downhill towards sign * axis (20 degrees)
    for _ in range(14):  # the actuators reach the tilt at 0.15 m/s in 1.2 s
        platform.apply(tilt)
    moved = platform.true_positions()[name] - start
    assert sign * moved[axis] > 0.05
    assert abs(moved[1 - axis]) < 0.3 * abs(moved[axis])


def test_raising_a_shared_actuator_disturbs_the_neighbour_but_not_the_opposite_module() -> None:
    # the height field alone: the draped sheet's surface without the cloth's sideways
    # motion (with it, the cloth that a rising actuator draws in moves a little everywhere)
    platform = SurfacePlatform(LAYOUT, params=WITHOUT_CLOTH_MOTION)
    platform.reset(
        Scene(
            (
                PlacedObject(with_name(get_object("sphere"), "near"), *LAYOUT.module_center(2)),
                PlacedObject(with_name(get_object("sphere"), "far"), *LAYOUT.module_center(1)),
            )
        )
    )
    start = platform.true_positions()
    commands = np.zeros(9)
    commands[[0, 3]] = 0.15  # the left column: A3 is shared by M0 and M2, A0 is M0's own
    for _ in range(10):
        platform.apply(commands)
    end = platform.true_positions()
    near = np.linalg.norm(end["near"][:2] - start["near"][:2])
    far = np.linalg.norm(end["far"][:2] - start["far"][:2])
    assert near > 0.02  # M2 shares A3: its surface tilts and the sphere rolls away from it
    assert far < 0.005  # M1 shares neither actuator


def test_an_object_that_crosses_the_outer_edge_falls_off() -> None:
    platform = SurfacePlatform(LAYOUT, params=TAUT)
    platform.reset(_scene("sphere", module=1))
    xy = np.asarray(LAYOUT.actuator_positions)
    observations = [platform.apply(-0.4 * xy[:, 0]) for _ in range(30)]
    kinds = _kinds(observations)
    assert "object_off_platform" in kinds
    assert platform.true_positions()["sphere"][2] < 0.3


def test_actuators_follow_their_commands_with_the_fabric_backends_lag() -> None:
    platform = SurfacePlatform(LAYOUT, SurfaceConfig(actuator_max_speed_m_s=None))
    platform.reset(Scene())
    commands = np.full(9, 0.1)
    obs = platform.apply(commands)
    expected = 0.1 * (1.0 - np.exp(-0.1 / 0.05))
    np.testing.assert_allclose(obs.actuator_heights, expected, rtol=1e-6)
    np.testing.assert_allclose(obs.applied_commands, commands)
    # by default the lag follows a reference that slews at the firmware's 0.15 m/s
    limited = SurfacePlatform(LAYOUT)
    limited.reset(Scene())
    heights = limited.apply(commands).actuator_heights
    assert np.all(heights < 0.015) and np.all(heights > 0.5 * 0.015)


def test_registry_offers_fabric_and_surface_and_reads_a_parameter_file(tmp_path) -> None:
    assert {"fabric", "surface", "sim", "mock", "hardware"} <= set(backend_names())
    params = SurfaceParams(inner_edge_sag_m=0.03, provenance={"note": "test"})
    path = save_params(params, tmp_path / "surface.yaml")
    with create_platform("surface", LAYOUT, {"config": path}) as platform:
        assert isinstance(platform, SurfacePlatform)
        assert platform.params.inner_edge_sag_m == 0.03
    with create_platform("surface", LAYOUT) as platform:
        assert isinstance(platform, SurfacePlatform)
        assert platform.params == default_params() == sheet_params("draped")
        assert platform.sheet == "draped"  # the fabric's default sheet's surface
    with create_platform("surface", LAYOUT, {"fabric": "taut"}) as platform:
        assert isinstance(platform, SurfacePlatform)
        assert platform.params == TAUT and platform.params.slack_ratio is None
        assert platform.sheet == "taut"
    with create_platform("surface", LAYOUT, {"fabric": "draped"}) as platform:
        assert isinstance(platform, SurfacePlatform)
        assert platform.params == sheet_params("draped")
        assert platform.params.slack_ratio is not None and platform.sheet == "draped"
    with pytest.raises(ConfigError, match="not both"):
        create_platform("surface", LAYOUT, {"fabric": "draped", "config": path})
    with pytest.raises(ConfigError, match="no surface parameters for the sheet 'silk'"):
        create_platform("surface", LAYOUT, {"fabric": "silk"})


def test_a_reach_task_succeeds_on_the_surface_backend() -> None:
    platform = SurfacePlatform(LAYOUT)
    start = LAYOUT.module_center(0)
    target = (0.3, -0.2)
    task = ReachTask(get_object("sphere"), start, target)
    config = platform_reach_config(platform, mode="closed-loop")  # the surface's tuning
    result = run_reach(platform, task, config, seed=0)
    assert result.outcome == "reached"
    assert result.final_error_m < 0.03


def test_a_large_scene_runs_with_dozens_of_objects() -> None:
    layout = Layout(16, 16)
    modules = range(0, layout.n_modules, 6)
    scene = Scene(
        tuple(
            PlacedObject(with_name(get_object("sphere"), f"s{m}"), *layout.module_center(m))
            for m in modules
        )
    )
    platform = SurfacePlatform(layout)
    obs = platform.reset(scene)
    assert len(obs.objects) == len(scene.objects) >= 40
    for _ in range(5):
        obs = platform.apply(platform.level())
    assert all(pose.valid for pose in obs.objects.values())
    assert "object_off_platform" not in _kinds([obs])


@pytest.mark.parametrize("grid", ["1x1", "2x2"])
def test_the_overview_camera_does_not_clip_the_objects(grid: str) -> None:
    """MuJoCo's near clipping plane is ``vis.map.znear × stat.extent``; the objects parked
    100 m away before a reset made the extent 200 m, so the plane lay 2 m from the camera
    and a rendered frame showed the floor without the objects."""
    import mujoco

    layout = Layout.from_grid(grid)
    with SurfacePlatform(layout) as platform:
        platform.reset(Scene((PlacedObject(get_object("sphere"), 0.0, 0.0),)))
        model, data = platform.model, platform.data
        camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "overview")
        distance = float(
            np.linalg.norm(data.cam_xpos[camera] - platform.true_positions()["sphere"])
        )
        near = float(model.vis.map.znear * model.stat.extent)
        far = float(model.vis.map.zfar * model.stat.extent)
        assert near < 0.5 * distance < distance < far


def test_constraint_islands_are_off_and_would_not_change_the_physics() -> None:
    """The builder turns MuJoCo's constraint islands off for speed (builder.CONSTRAINT_ISLANDS);
    with them on, the same scene under the same commands ends within 1e-6 m."""
    import mujoco

    layout = Layout(3, 3)
    sphere = get_object("sphere")
    scene = Scene(
        tuple(PlacedObject(with_name(sphere, f"s{m}"), *layout.module_center(m)) for m in (0, 4, 8))
    )
    xy = np.asarray(layout.actuator_positions)
    commands = [0.05 * np.sin(0.3 * k + 3.0 * xy[:, 0]) for k in range(20)]
    island = int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    ends = []
    for islands in (False, True):
        platform = SurfacePlatform(layout)
        platform.reset(scene)
        assert platform.model.opt.disableflags & island
        if islands:
            platform.model.opt.disableflags &= ~island
        for command in commands:
            platform.apply(command)
        ends.append(np.array([platform.true_positions()[o.spec.name] for o in scene.objects]))
    moved = np.linalg.norm(ends[0][:, :2] - np.array([(o.x, o.y) for o in scene.objects]), axis=1)
    assert moved.max() > 0.005  # the wave moves them: the comparison is not of resting objects
    assert np.abs(ends[0] - ends[1]).max() < 1e-6


@pytest.mark.parametrize("update", ["period", "step"])
@pytest.mark.parametrize("name", ["puck", "sphere"])
def test_the_cloths_sideways_motion_carries_a_resting_object_with_it(
    update: str, name: str
) -> None:
    """With ``cloth_carry_gain`` the objects step in the frame of the cloth under them: a
    puck (its friction holds it on this 4.6° tilt) and a sphere (its rolling friction does)
    move by what the cloth moved where they are, on top of what the tilt alone does."""
    from mantagrid.surface.carry import CarrySample, predicted_displacement

    layout = Layout(1, 1)
    start = (0.05, -0.05)
    commands = np.zeros(layout.n_actuators)
    commands[[0, 1]] = 0.04  # the +y edge rises 4 cm
    moved = {}
    for gain in (0.0, 0.3):
        params = FLAT.model_copy(update={"cloth_carry_gain": gain, "cloth_carry_length_m": 0.3})
        platform = SurfacePlatform(layout, SurfaceConfig(tile_update=update), params=params)
        platform.reset(Scene((PlacedObject(get_object(name), *start),)))
        before = platform.true_positions()[name][:2].copy()
        for k in range(20):
            platform.apply(commands * min(1.0, (k + 1) / 10))
        moved[gain] = platform.true_positions()[name][:2] - before
    sample = CarrySample(commands, np.array([start]), np.zeros((1, 2)))
    cloth = predicted_displacement(layout, 0.3, 0.3, sample)[0]
    assert cloth[1] > 0.004  # towards the rising edge
    np.testing.assert_allclose(moved[0.3] - moved[0.0], cloth, atol=0.1 * np.linalg.norm(cloth))


def test_the_cloths_motion_is_fitted_on_a_draped_sheet_only() -> None:
    from mantagrid.calibration.surface import calibrate
    from mantagrid.platform.fabric import FabricPlatformConfig

    with pytest.raises(ConfigError, match="draped sheet only"):
        calibrate(fabric_config=FabricPlatformConfig.taut(), fit_cloth_carry=True)


def test_the_registry_sets_the_surfaces_actuator_speed_limit() -> None:
    with create_platform("surface", LAYOUT) as platform:
        assert isinstance(platform, SurfacePlatform)
        assert platform.config.actuator_max_speed_m_s == 0.15  # the firmware's, by default
    options = {"fabric": "taut", "actuator_max_speed_m_s": None}
    with create_platform("surface", LAYOUT, options) as platform:
        assert isinstance(platform, SurfacePlatform)
        assert platform.config.actuator_max_speed_m_s is None and platform.sheet == "taut"
    with pytest.raises(ConfigError, match="actuator_max_speed_m_s"):
        create_platform("surface", LAYOUT, {"actuator_max_speed_m_s": -1.0})


def test_the_learning_environments_surface_keeps_the_lag_alone() -> None:
    """Their trained policies and baselines were made with unlimited actuators."""
    from mantagrid.rl.platforms import build_platform

    for options in (None, {"fabric": "taut"}):
        platform = build_platform("surface", LAYOUT, None, options)
        assert isinstance(platform, SurfacePlatform)
        assert platform.config.actuator_max_speed_m_s is None and platform.sheet == "taut"
        platform.close()
    noisy = build_platform("surface", LAYOUT, TrackerConfig(noise_std_m=0.001))
    assert isinstance(noisy, SurfacePlatform) and noisy.config.actuator_max_speed_m_s is None
    noisy.close()

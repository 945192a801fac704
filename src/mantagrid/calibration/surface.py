"""Calibrate the surface backend against the fabric simulation.

Two stages, both measured on the fabric backend and reproduced on the surface backend:

1. **Static shapes.** The bare sheet is held in a set of actuator configurations (level,
   tilts, raised and lowered corners and centres, a saddle, a pass-like slope, seeded random
   ones); after it settles its vertices between the actuators are the samples that
   :func:`mantagrid.surface.fit.fit_shape` fits the sag and stretch parameters to (of a
   draped sheet, only the vertices where it is gentle enough for an object to rest,
   ``RESTING_SLOPE``; its boundaries are the catenaries of its cloth, not fitted). The
   fabric's margin hangs as a curtain under the outer boundary, so it is not fitted: the
   surface model gives it a steep skirt (``margin_droop``) an object falls off.
2. **Short trajectories.** Each object starts at the centre of M0 and the whole platform
   tilts along +x on a ramp (to 22 degrees in 2 s, past every object's break-away). The
   object's tracked path on the fabric is the reference; on the surface backend the
   object's resistance (rolling friction for rolling objects, sliding friction for the
   others) and a translational damping (per unit mass, 1/s) are searched (coordinate
   descent, golden sections) to minimise the path RMSE. They stand for what the rigid
   surface lacks: the fabric's dent under the object and its losses.

The result is a :class:`~mantagrid.surface.params.SurfaceParams` with a ``provenance`` block
holding the fit's figures, written to YAML for ``--backend surface --config FILE``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import mantagrid
from mantagrid.calibration.surface_carry import (
    HELD_OUT,
    cloth_motion_provenance,
    fit_cloth_motion,
)
from mantagrid.errors import ConfigError
from mantagrid.experiments.executors import TrialExecutor
from mantagrid.experiments.trials import Trial
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec, resolve_object
from mantagrid.platform.base import FloatArray, PlacedObject, Platform, Scene
from mantagrid.platform.fabric.config import DrapedSheet, FabricPlatformConfig
from mantagrid.platform.surface.config import SurfaceConfig
from mantagrid.platform.surface.platform import SurfacePlatform
from mantagrid.surface.carry import CarrySample
from mantagrid.surface.fit import ShapeFit, ShapeSample, ShapeSearch, fit_shape
from mantagrid.surface.params import SurfaceParams

ROLLING_SHAPES = ("sphere", "ellipsoid")
"""Label prefix of shape samples that are measured and reported but not fitted."""
SETTLE_PERIODS = 20
LEVEL_WEIGHT = 3.0
"""Objects rest and are positioned near level most of the time: that shape counts more."""
TRAJECTORY_S = 3.0
RAMP_S = 2.0
RAMP_SLOPE = 0.4
"""The tilt ramps to 0.4 (22 degrees): every catalogue object breaks away on the fabric."""
DAMPING_RANGE_PER_S = (0.0, 8.0)
RESTING_SLOPE = 0.6
"""A draped sheet is fitted where objects can be: where it is no steeper than this (31
degrees; beyond, every catalogue object slides). Its steep flanks by the raised actuators,
where the cloth also moves sideways, would otherwise decide the fit."""
STOP_X_M = 0.4  # the comparison stops when the object nears the far edge

Progress = Callable[[str], None]


@dataclass(frozen=True)
class TrajectoryFit:
    object_name: str
    ramp_slope: float
    damping_per_s: float
    friction: tuple[float, float, float]
    rmse_undamped_m: float
    rmse_fitted_m: float
    fabric_track: FloatArray
    surface_track: FloatArray

    def to_dict(self) -> dict[str, Any]:
        return {
            "object": self.object_name,
            "ramp_slope": self.ramp_slope,
            "damping_per_s": round(self.damping_per_s, 4),
            "friction": [float(f"{v:.4g}") for v in self.friction],
            "path_rmse_catalogue_m": round(self.rmse_undamped_m, 4),
            "path_rmse_fitted_m": round(self.rmse_fitted_m, 4),
        }


@dataclass
class Calibration:
    params: SurfaceParams
    shape: ShapeFit
    samples: list[ShapeSample]
    trajectories: list[TrajectoryFit] = field(default_factory=list)


def shape_configurations(
    layout: Layout, seed: int = 0, n_random: int = 3
) -> list[tuple[str, FloatArray]]:
    """Labelled actuator configurations for the static stage (any grid)."""
    xy = np.asarray(layout.actuator_positions)
    half_w = max(layout.width_m / 2, 1e-9)
    half_h = max(layout.height_m / 2, 1e-9)
    centre = int(np.argmin(np.hypot(xy[:, 0], xy[:, 1])))
    corner = 0
    configs: list[tuple[str, FloatArray]] = [
        ("level", np.zeros(layout.n_actuators)),
        ("tilt x 0.15", -0.15 * xy[:, 0] / half_w),
        ("tilt y 0.10", 0.10 * xy[:, 1] / half_h),
        ("tilt diagonal", 0.08 * (xy[:, 0] / half_w + xy[:, 1] / half_h)),
        ("saddle", 0.10 * (xy[:, 0] / half_w) * (xy[:, 1] / half_h)),
    ]
    raised = np.zeros(layout.n_actuators)
    raised[corner] = 0.2
    configs.append(("corner +0.20", raised))
    for h in (-0.15, 0.15):
        bump = np.zeros(layout.n_actuators)
        bump[centre] = h
        configs.append((f"centre {h:+.2f}", bump))
    # what the position controller does: one module's corners on a tilted plane
    m0 = np.zeros(layout.n_actuators)
    cx, cy = layout.module_center(0)
    for a in layout.actuators_of(0):
        ax_, ay_ = layout.actuator_xy(a)
        m0[a] = 0.15 * (ax_ - cx) + 0.10 * (ay_ - cy)
    configs.append(("M0 plane tilt", m0))
    src, dst = 0, 1 if layout.cols > 1 else min(layout.cols, layout.n_modules - 1)
    if src != dst:
        pass_like = np.zeros(layout.n_actuators)
        shared = set(layout.shared_actuators(src, dst))
        for a in layout.actuators_of(src):
            if a not in shared:
                pass_like[a] = 0.12
        for a in layout.actuators_of(dst):
            if a not in shared:
                pass_like[a] = -0.06
        configs.append(("pass M0->M1", pass_like))
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5AF]))
    for k in range(n_random):
        configs.append((f"{HELD_OUT}random {k}", rng.uniform(-0.15, 0.15, layout.n_actuators)))
    return configs


def measure_fabric_shapes(
    layout: Layout,
    configs: Sequence[tuple[str, FloatArray]],
    progress: Progress,
    fabric_config: FabricPlatformConfig | None = None,
    carry_out: list[CarrySample] | None = None,
) -> list[ShapeSample]:
    """Hold each configuration on the bare fabric until it settles; sample its vertices.

    With ``carry_out`` (a draped sheet) also how far the cloth moved sideways from where it
    hangs level: every vertex where objects can be in both, appended as one
    :class:`CarrySample` per configuration but the level one (which must come first)."""
    from mantagrid.platform.fabric import FabricPlatform, TautSheet

    samples = []
    fabric = FabricPlatform(layout, fabric_config)
    with fabric:
        rest = fabric.config.rest_height_m
        # the margin hangs as a curtain (its vertices fall ~9 cm, and inwards, under the
        # outer boundary): only the sheet between the actuators is fitted
        ny, nx = fabric.built.sheet.shape
        sheet = fabric.config.fabric
        margin = 1 if isinstance(sheet, TautSheet) and sheet.margin_m > 0 else 0
        rows, cols = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
        inner = (
            (rows >= margin) & (rows < ny - margin) & (cols >= margin) & (cols < nx - margin)
        ).reshape(-1)
        draped = not isinstance(sheet, TautSheet)
        level: tuple[FloatArray, NDArray[np.bool_]] | None = None
        for label, heights in configs:
            fabric.reset(Scene())
            for _ in range(SETTLE_PERIODS):
                fabric.apply(heights)
            all_vertices = fabric.fabric_vertices()
            keep = inner & (
                _vertex_slopes(all_vertices, (ny, nx)) <= RESTING_SLOPE if draped else True
            )
            if carry_out is not None:
                if level is None:
                    if label != "level" or np.any(heights != 0.0):
                        raise ValueError("the cloth's motion is measured from level: first")
                    level = (all_vertices.copy(), keep.copy())
                else:
                    both = keep & level[1]
                    carry_out.append(
                        CarrySample(
                            fabric.actuator_heights(),
                            level[0][both, :2],
                            all_vertices[both, :2] - level[0][both, :2],
                            label,
                        )
                    )
            vertices = all_vertices[keep]
            points = np.column_stack([vertices[:, :2], vertices[:, 2] - rest])
            weight = LEVEL_WEIGHT if label == "level" else 1.0
            samples.append(ShapeSample(fabric.actuator_heights(), points, label, weight))
            progress(f"shape {label}: {points.shape[0]} fabric vertices")
    return samples


def _vertex_slopes(vertices: FloatArray, shape: tuple[int, int]) -> FloatArray:
    """The sheet's slope at each vertex of its (rows, cols) grid (central differences over
    the neighbouring vertices, wherever the cloth has moved them)."""
    grid = vertices.reshape(*shape, 3)
    run_x = np.maximum(np.abs(np.gradient(grid[..., 0], axis=1)), 1e-6)
    run_y = np.maximum(np.abs(np.gradient(grid[..., 1], axis=0)), 1e-6)
    slope_x = np.gradient(grid[..., 2], axis=1) / run_x
    slope_y = np.gradient(grid[..., 2], axis=0) / run_y
    return np.hypot(slope_x, slope_y).reshape(-1)


def _triple(values: tuple[float, float, float]) -> str:
    return "(" + ", ".join(f"{v:.3g}" for v in values) + ")"


def ramp_slope(spec: ObjectSpec) -> float:
    """Final slope of the calibration tilt (the same for every object: the point at which
    each breaks away is part of what is fitted)."""
    return RAMP_SLOPE


def ramp_commands(layout: Layout, slope: float, period_s: float) -> list[FloatArray]:
    """A tilt along +x (downhill towards +x) ramping from level to ``slope`` over RAMP_S."""
    xy = np.asarray(layout.actuator_positions)
    steps = int(round(TRAJECTORY_S / period_s))
    return [-min(1.0, (k + 1) * period_s / RAMP_S) * slope * xy[:, 0] for k in range(steps)]


def run_trajectory(
    platform: Platform, spec: ObjectSpec, start: tuple[float, float], commands: list[FloatArray]
) -> FloatArray:
    """(N, 3): time, x, y of the tracked object, one row per control period, cut at STOP_X_M."""
    obs = platform.reset(Scene((PlacedObject(spec, *start),)))
    rows = [(obs.time_s, *obs.pose(spec.name).xy)]
    for command in commands:
        obs = platform.apply(command)
        x, y = obs.pose(spec.name).xy
        rows.append((obs.time_s, x, y))
        if x > STOP_X_M:
            break
    return np.array(rows, dtype=float)


def path_rmse(reference: FloatArray, track: FloatArray) -> float:
    """RMS distance between two tracks at the reference's times; a track that stopped early
    (left the comparison region) is held at its last point."""
    n = reference.shape[0]
    aligned = np.empty((n, 2))
    m = min(n, track.shape[0])
    aligned[:m] = track[:m, 1:]
    aligned[m:] = track[m - 1, 1:]
    ref = reference[:, 1:]
    return float(np.sqrt(np.mean(np.sum((aligned - ref) ** 2, axis=1))))


def shape_rmse(layout: Layout, params: SurfaceParams, sample: ShapeSample) -> float:
    from mantagrid.surface.shape import SurfaceShape

    z, _ = SurfaceShape(layout, params).height(
        sample.points[:, 0], sample.points[:, 1], sample.actuator_heights
    )
    return float(np.sqrt(np.mean((z - sample.points[:, 2]) ** 2)))


def _golden(cost: Callable[[float], float], lo: float, hi: float, iterations: int) -> float:
    """The minimiser of ``cost`` on [lo, hi] by golden-section search (ends included)."""
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    fa, fb = cost(a), cost(b)
    for _ in range(iterations):
        if fa <= fb:
            hi, b, fb = b, a, fa
            a = hi - ratio * (hi - lo)
            fa = cost(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + ratio * (hi - lo)
            fb = cost(b)
    candidates = [(fa, a), (fb, b), (cost(lo), lo), (cost(hi), hi)]
    return min(candidates)[1]


def resistance_range(spec: ObjectSpec) -> tuple[float, float]:
    """Search range of the friction term that holds the object back: rolling friction
    (metres, log10) for rolling objects, sliding friction for sliding ones."""
    if spec.shape in ROLLING_SHAPES:
        return (-5.0, -2.0)
    return (0.05, 0.8)


def with_resistance(spec: ObjectSpec, value: float) -> tuple[float, float, float]:
    slide, torsion, roll = spec.friction
    if spec.shape in ROLLING_SHAPES:
        return (slide, torsion, 10.0**value)
    return (value, torsion, roll)


def fit_object(
    layout: Layout,
    spec: ObjectSpec,
    params: SurfaceParams,
    config: SurfaceConfig,
    reference: FloatArray,
    commands: list[FloatArray],
    rounds: int = 2,
    iterations: int = 10,
) -> tuple[SurfaceParams, float, float, FloatArray]:
    """Fit the object's resistance (friction) and damping to the fabric's path by
    coordinate descent; return (params with the object's entries, RMSE with the catalogue
    values, RMSE fitted, fitted track)."""
    start = layout.module_center(0)

    def params_for(resistance: float | None, damping: float) -> SurfaceParams:
        friction = dict(params.object_friction)
        if resistance is not None:
            friction[spec.name] = with_resistance(spec, resistance)
        return params.model_copy(
            update={
                "linear_damping_per_s": {**params.linear_damping_per_s, spec.name: damping},
                "object_friction": friction,
            }
        )

    def track_for(candidate: SurfaceParams) -> FloatArray:
        with SurfacePlatform(layout, config, candidate) as surface:
            return run_trajectory(surface, spec, start, commands[: reference.shape[0] + 5])

    def cost(candidate: SurfaceParams) -> float:
        return path_rmse(reference, track_for(candidate))

    catalogue = cost(params_for(None, 0.0))
    lo, hi = resistance_range(spec)
    slide, _, roll = spec.friction
    resistance = math.log10(max(roll, 1e-5)) if spec.shape in ROLLING_SHAPES else slide
    damping = 0.0

    def with_damping(fixed: float) -> Callable[[float], float]:
        return lambda r: cost(params_for(r, fixed))

    def with_resistance_fixed(fixed: float) -> Callable[[float], float]:
        return lambda d: cost(params_for(fixed, d))

    for _ in range(rounds):
        resistance = _golden(with_damping(damping), lo, hi, iterations)
        damping = _golden(with_resistance_fixed(resistance), *DAMPING_RANGE_PER_S, iterations)
    best = params_for(resistance, damping)
    fitted = cost(best)
    if catalogue <= fitted:
        best, fitted = params_for(None, 0.0), catalogue
    return best, catalogue, fitted, track_for(best)


def calibrate(
    grid: str = "2x2",
    objects: Sequence[str] = ("sphere", "egg", "apple", "dice", "cube", "puck", "cylinder"),
    seed: int = 0,
    n_random: int = 3,
    search: ShapeSearch | None = None,
    config: SurfaceConfig | None = None,
    progress: Progress = lambda message: None,
    executor: TrialExecutor | None = None,
    work_dir: Path | None = None,
    fabric_config: FabricPlatformConfig | None = None,
    command: str | None = None,
    fit_cloth_carry: bool = False,
) -> Calibration:
    """Fit the surface model to the fabric simulation of ``grid`` (on ``fabric_config``'s
    sheet; default the fabric backend's default): the static shapes here, the objects'
    trajectory fits here too, or each as a trial on ``executor`` (its rows under
    ``work_dir``, resumable; the same parameters, :func:`fit_objects_as_trials`).

    A draped sheet is fitted as one: its boundaries hang as the catenaries of its own
    ``slack_ratio`` (not fitted), only the interior bump is, and it has no margin; with
    ``fit_cloth_carry`` its cloth's sideways motion is fitted too (:mod:`mantagrid.surface.carry`,
    from the same held shapes), and the objects' paths are fitted with it."""
    layout = Layout.from_grid(grid)
    config = config or SurfaceConfig()
    fabric_config = fabric_config or FabricPlatformConfig()
    sheet = fabric_config.fabric
    base = SurfaceParams()
    if isinstance(sheet, DrapedSheet):
        base = SurfaceParams(margin_m=0.0, contact_offset_m=sheet.radius_m)
        search = ShapeSearch.draped(sheet.slack_ratio)
    configs = shape_configurations(layout, seed, n_random)
    if fit_cloth_carry and not isinstance(sheet, DrapedSheet):
        raise ConfigError("the cloth's sideways motion is fitted on a draped sheet only")
    carry_samples: list[CarrySample] | None = [] if fit_cloth_carry else None
    samples = measure_fabric_shapes(layout, configs, progress, fabric_config, carry_samples)
    fitted = [sample for sample in samples if not sample.label.startswith(HELD_OUT)]
    shape = fit_shape(layout, fitted, base, search)
    carry = fit_cloth_motion(layout, carry_samples, progress) if carry_samples else None
    held_out = {
        sample.label: shape_rmse(layout, shape.params, sample)
        for sample in samples
        if sample.label.startswith(HELD_OUT)
    }
    progress(
        f"shape fit: RMSE {1000 * shape.rmse_m:.1f} mm (bilinear patches alone "
        f"{1000 * shape.plane_rmse_m:.1f} mm)"
    )
    params = shape.params
    if carry is not None:
        params = params.model_copy(
            update={"cloth_carry_gain": carry.gain, "cloth_carry_length_m": carry.length_m}
        )
    calibration = Calibration(params, shape, samples)
    if objects and executor is not None:
        params = fit_objects_as_trials(
            grid, objects, params, config, executor, work_dir, calibration, progress, fabric_config
        )
    elif objects:
        params = _fit_objects_here(
            layout, objects, params, config, calibration, progress, fabric_config
        )
    provenance = _provenance(grid, seed, command, fabric_config, configs, shape, held_out)
    provenance["trajectories"] = [t.to_dict() for t in calibration.trajectories]
    if carry is not None and carry_samples:
        provenance["cloth_carry"] = cloth_motion_provenance(layout, carry, carry_samples)
    calibration.params = SurfaceParams.model_validate(
        {**params.model_dump(), "provenance": provenance}
    )
    return calibration


def _provenance(
    grid: str,
    seed: int,
    command: str | None,
    fabric_config: FabricPlatformConfig,
    configs: Sequence[tuple[str, Any]],
    shape: ShapeFit,
    held_out: Mapping[str, float],
) -> dict[str, Any]:
    """Where a calibration's parameters come from, and how well its shape fits."""
    return {
        "made_by": f"mantagrid {mantagrid.__version__} "
        f"`{command or f'mantagrid surface calibrate --grid {grid}'}`",
        "reference": "the MuJoCo fabric backend (FabricPlatform) on the "
        + (
            "default FabricPlatformConfig"
            if fabric_config == FabricPlatformConfig()
            else f"{fabric_config.fabric.kind} sheet of the config in fabric_config"
        ),
        "fabric_config": fabric_config.model_dump(mode="json"),
        "grid": grid,
        "seed": seed,
        "shape_samples": [label for label, _ in configs],
        "shape_rmse_m": round(shape.rmse_m, 5),
        "shape_rmse_bilinear_only_m": round(shape.plane_rmse_m, 5),
        "shape_rmse_per_sample_m": {k: round(v, 5) for k, v in shape.per_sample_rmse_m.items()},
        "shape_rmse_held_out_m": {k: round(v, 5) for k, v in held_out.items()},
    }


def _report(fit: TrajectoryFit, progress: Progress) -> None:
    progress(
        f"trajectory {fit.object_name}: friction {_triple(fit.friction)}, damping "
        f"{fit.damping_per_s:.2f}/s; path RMSE {100 * fit.rmse_undamped_m:.1f} cm with the "
        f"catalogue's friction -> {100 * fit.rmse_fitted_m:.1f} cm fitted"
    )


def _fit_one(
    layout: Layout,
    fabric: Platform,
    name: str,
    params: SurfaceParams,
    config: SurfaceConfig,
) -> tuple[SurfaceParams, TrajectoryFit]:
    """One object's path on the fabric and its fit on the surface: ``params`` with the
    object's entries, and the fit."""
    spec = resolve_object(name)
    slope = ramp_slope(spec)
    commands = ramp_commands(layout, slope, fabric.control_period_s)
    reference = run_trajectory(fabric, spec, layout.module_center(0), commands)
    params, before, after, track = fit_object(layout, spec, params, config, reference, commands)
    value = params.damping_for(spec.name)
    friction = params.friction_for(spec.name, spec.friction)
    fit = TrajectoryFit(spec.name, slope, value, friction, before, after, reference, track)
    return params, fit


def _fit_objects_here(
    layout: Layout,
    objects: Sequence[str],
    params: SurfaceParams,
    config: SurfaceConfig,
    calibration: Calibration,
    progress: Progress,
    fabric_config: FabricPlatformConfig | None = None,
) -> SurfaceParams:
    """The objects' fits in this process, one after the other on one fabric platform."""
    from mantagrid.platform.fabric import FabricPlatform

    with FabricPlatform(layout, fabric_config) as fabric:
        for name in objects:
            params, fit = _fit_one(layout, fabric, name, params, config)
            calibration.trajectories.append(fit)
            _report(fit, progress)
    return params


def object_fit_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    """One object's trajectory fit as a trial (the runner's executors ship it): its entries
    in the parameters (damping; friction unless the catalogue's stayed better) and the fit.
    An object's fit reads only its own entries, so the fits are independent."""
    from mantagrid.platform.fabric import FabricPlatform

    layout = Layout.from_grid(str(trial.params["grid"]))
    base = SurfaceParams.model_validate(trial.params["params"])
    config = SurfaceConfig.model_validate(trial.params["config"])
    name = str(trial.params["object"])
    fabric_config = FabricPlatformConfig.model_validate(trial.params["fabric_config"])
    with FabricPlatform(layout, fabric_config) as fabric:
        params, fit = _fit_one(layout, fabric, name, base, config)
    friction = params.object_friction.get(fit.object_name)
    return {
        "object": fit.object_name,
        "damping_entry": params.linear_damping_per_s[fit.object_name],
        "friction_entry": None if friction is None else list(friction),
        "ramp_slope": fit.ramp_slope,
        "damping_per_s": fit.damping_per_s,
        "friction": list(fit.friction),
        "rmse_undamped_m": fit.rmse_undamped_m,
        "rmse_fitted_m": fit.rmse_fitted_m,
        "fabric_track": fit.fabric_track,
        "surface_track": fit.surface_track,
    }


def fit_objects_as_trials(
    grid: str,
    objects: Sequence[str],
    params: SurfaceParams,
    config: SurfaceConfig,
    executor: TrialExecutor,
    work_dir: Path | None,
    calibration: Calibration,
    progress: Progress,
    fabric_config: FabricPlatformConfig | None = None,
) -> SurfaceParams:
    """The objects' fits as trials on ``executor`` (rows under ``work_dir``), merged in
    the objects' order into ``params``: the parameters the one-process fit gives."""
    import tempfile

    from mantagrid.experiments.runner import run_trials
    from mantagrid.experiments.trials import config_digest

    data = {
        "grid": grid,
        "params": params.model_dump(mode="json"),
        "config": config.model_dump(mode="json"),
        "fabric_config": (fabric_config or FabricPlatformConfig()).model_dump(mode="json"),
    }
    definition = f"{mantagrid.__version__}+{config_digest(data)}"
    trials = [
        Trial(f"object-{name}", {**data, "object": name}, definition=definition) for name in objects
    ]
    with tempfile.TemporaryDirectory() as scratch:
        rows = run_trials(
            trials,
            object_fit_trial,
            work_dir or Path(scratch),
            show_progress=False,
            description="trajectory fits",
            executor=executor,
        )
    damping = dict(params.linear_damping_per_s)
    friction = dict(params.object_friction)
    for row in rows:
        name = str(row["object"])
        damping[name] = float(row["damping_entry"])
        if row["friction_entry"] is not None:
            a, b, c = (float(v) for v in row["friction_entry"])
            friction[name] = (a, b, c)
        fit = TrajectoryFit(
            name,
            float(row["ramp_slope"]),
            float(row["damping_per_s"]),
            (float(row["friction"][0]), float(row["friction"][1]), float(row["friction"][2])),
            float(row["rmse_undamped_m"]),
            float(row["rmse_fitted_m"]),
            np.asarray(row["fabric_track"], dtype=float),
            np.asarray(row["surface_track"], dtype=float),
        )
        calibration.trajectories.append(fit)
        _report(fit, progress)
    return params.model_copy(update={"linear_damping_per_s": damping, "object_friction": friction})

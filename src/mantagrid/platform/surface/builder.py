"""Build the surface backend's MuJoCo model: objects, one contact tile per object, a floor.

The sheet is not a MuJoCo body. Under each object lies a plane, its "tile" (a mocap body),
that the stepping code places every physics step on the plane tangent to the computed
surface below the object. Each object collides only with its own tile (an explicit contact
pair with the object's friction, condim 6), with the other objects and with the floor, so
MuJoCo's contact physics (friction cones, rolling and torsional friction, object-object
impacts) stays, while the sheet costs one plane contact per object instead of a flex.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mantagrid.errors import SimulationError
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.fabric.builder import add_object, object_body_name
from mantagrid.platform.surface.config import SurfaceConfig
from mantagrid.surface.params import SurfaceParams


def tile_body_name(name: str) -> str:
    return f"tile_{name}"


CONSTRAINT_ISLANDS = False
"""Whether MuJoCo splits the constraints into islands (its default since 3.2). Each object
on the surface is an island of its own, and with many objects the bookkeeping costs more
than it saves: on 9x9 with 81 spheres a bare ``mj_step`` runs 30x real time without islands
against 25x with them, the Platform loop 24x against 21x; on 3x3 with two objects no
difference. The trajectories agree to 1e-8 m (the solver solves the same problem; a test
checks it), so this is a choice of how to compute, not of the physics."""


@dataclass(frozen=True)
class SurfaceModel:
    model: mujoco.MjModel
    objects: tuple[ObjectSpec, ...]
    object_qpos: np.ndarray
    object_dof: np.ndarray
    object_body: np.ndarray
    tile_mocap: np.ndarray
    tile_geom: np.ndarray


def build_surface_model(
    layout: Layout,
    config: SurfaceConfig,
    params: SurfaceParams,
    objects: Sequence[ObjectSpec] = (),
) -> SurfaceModel:
    spec = mujoco.MjSpec()
    spec.modelname = f"mantagrid-surface-{layout.grid}"
    spec.option.timestep = config.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.iterations = config.solver_iterations
    spec.option.noslip_iterations = config.noslip_iterations
    if not CONSTRAINT_ISLANDS:
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    extent = max(layout.width_m, layout.height_m) + 2 * params.margin_m
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[extent, extent, 0.05],
        contype=2,
        conaffinity=2,
        rgba=[0.8, 0.8, 0.8, 1],
    )
    rest = config.rest_height_m
    # the scene's size for rendering (MuJoCo's near clipping plane is vis.map.znear times
    # it): set, since the objects parked 100 m away until a reset would make it 200 m and
    # put the near plane 2 m from the camera, beyond the objects
    spec.stat.extent = extent
    spec.stat.center = [0.0, 0.0, rest]
    spec.worldbody.add_light(pos=[0.0, 0.0, rest + 3.0], dir=[0.0, 0.0, -1.0], diffuse=[0.8] * 3)
    spec.worldbody.add_camera(
        name="overview",
        pos=[0, -0.95 * extent - 0.35, rest + 0.95 * extent + 0.35],
        xyaxes=[1, 0, 0, 0, 0.7071, 0.7071],
    )
    for index, obj in enumerate(objects):
        geom = add_object(spec, obj, index)
        tile = spec.worldbody.add_body(
            name=tile_body_name(obj.name), pos=[100.0 + 5 * index, 0.0, -10.0], mocap=True
        )
        half = obj.footprint_radius_m + config.tile_margin_m
        # a plane is a half-space: however fast the surface rises under the object, the
        # contact pushes it up (a thin box would let it tunnel through)
        tile_geom = tile.add_geom(
            name=f"{tile_body_name(obj.name)}_geom",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[half, half, 0.01],
            contype=0,
            conaffinity=0,
            rgba=[0.2, 0.45, 0.75, 0.6],
        )
        slide, torsion, roll = params.friction_for(obj.name, obj.friction)
        spec.add_pair(
            geomname1=geom.name,
            geomname2=tile_geom.name,
            condim=6,
            friction=[slide, slide, torsion, roll, roll],
            solref=[0.004, 1.0],
        )
    return _indexed(spec.compile(), objects, params)


def _indexed(
    model: mujoco.MjModel, objects: Sequence[ObjectSpec], params: SurfaceParams
) -> SurfaceModel:
    """The compiled model with the addresses of its objects and tiles, and their damping."""
    object_qpos, object_dof, object_body, tile_mocap, tile_geom = [], [], [], [], []
    for obj in objects:
        joint = model.joint(f"{object_body_name(obj.name)}_free")
        object_qpos.append(int(joint.qposadr[0]))
        dof = int(joint.dofadr[0])
        object_dof.append(dof)
        object_body.append(int(model.body(object_body_name(obj.name)).id))
        tile_mocap.append(int(model.body_mocapid[model.body(tile_body_name(obj.name)).id]))
        tile_geom.append(int(model.geom(f"{tile_body_name(obj.name)}_geom").id))
        model.dof_damping[dof : dof + 3] = params.damping_for(obj.name) * obj.mass_kg
    n = len(objects)
    if (
        model.nq != 7 * n or model.nv != 6 * n or model.nmocap != n or tile_mocap != list(range(n))
    ):  # the stepping code reads qpos, qvel and mocap as (n, 7), (n, 6), (n, 3) views
        raise SimulationError("surface model layout changed: objects and tiles only, in order")
    return SurfaceModel(
        model=model,
        objects=tuple(objects),
        object_qpos=np.array(object_qpos, dtype=int),
        object_dof=np.array(object_dof, dtype=int),
        object_body=np.array(object_body, dtype=int),
        tile_mocap=np.array(tile_mocap, dtype=int),
        tile_geom=np.array(tile_geom, dtype=int),
    )

"""Build the MuJoCo model of a platform: layout + fabric settings + objects -> MjModel.

Building is kept apart from stepping (dm_control / MjSpec style). The model holds:

- one actuator body per actuator at ``(x_i, y_i, rest_height)`` on a vertical slide joint
  limited to the stroke, driven by a position actuator (``ctrlrange`` = stroke) behind a
  first-order command filter;
- one fabric sheet (``flexcomp``, 2-D triangles, elastic membrane) on a grid that has a vertex
  on every actuator; those vertices are re-pointed to the actuator bodies, so the sheet is
  held exactly at the actuator tops (``flexcomp pin`` could only pin to the sheet's own
  parent body) and the free vertices hang between them and over the margin;
- each object a free body with the catalogue's shape, mass and friction (condim 6, so rolling
  and torsional friction let objects come to rest);
- a floor far below (only objects collide with it) and an overview camera.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import FloatArray
from mantagrid.platform.fabric.config import FabricPlatformConfig

FABRIC_NAME = "fabric"

# collision bits: 1 = fabric <-> objects, 2 = floor <-> objects
_FABRIC_BITS = 1
_FLOOR_BITS = 2
_OBJECT_BITS = _FABRIC_BITS | _FLOOR_BITS


def actuator_body_name(actuator: int) -> str:
    return f"actuator_{actuator}"


def object_body_name(name: str) -> str:
    return f"object_{name}"


@dataclass(frozen=True)
class FabricGrid:
    """The rest geometry of the fabric mesh: vertex coordinates along x and y."""

    xs: FloatArray
    ys: FloatArray

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.ys), len(self.xs))

    @property
    def n_vertices(self) -> int:
        return len(self.xs) * len(self.ys)

    def vertex_index(self, ix: int, iy: int) -> int:
        return iy * len(self.xs) + ix

    def nearest_vertex(self, x: float, y: float) -> int:
        ix = int(np.argmin(np.abs(self.xs - x)))
        iy = int(np.argmin(np.abs(self.ys - y)))
        return self.vertex_index(ix, iy)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the sheet at rest."""
        return (float(self.xs[0]), float(self.xs[-1]), float(self.ys[0]), float(self.ys[-1]))


def fabric_grid(layout: Layout, cells_per_module: int, margin_m: float) -> FabricGrid:
    """Vertex lines: ``cells_per_module`` cells per module pitch, plus one margin line."""

    def axis(n_modules: int) -> FloatArray:
        half = n_modules * layout.pitch_m / 2
        inner = np.linspace(-half, half, n_modules * cells_per_module + 1)
        if margin_m <= 0.0:
            return inner
        return np.concatenate([[-half - margin_m], inner, [half + margin_m]])

    return FabricGrid(xs=axis(layout.cols), ys=axis(layout.rows))


@dataclass(frozen=True)
class BuiltModel:
    """A compiled model and the indices the simulator needs."""

    model: mujoco.MjModel
    layout: Layout
    config: FabricPlatformConfig
    objects: tuple[ObjectSpec, ...]
    grid: FabricGrid
    actuator_qpos: np.ndarray  # qpos address of each actuator's slide joint
    actuator_dof: np.ndarray
    actuator_ctrl: np.ndarray  # index in data.ctrl for each actuator
    object_qpos: np.ndarray  # (n_objects,) start address of each free joint in qpos
    object_dof: np.ndarray
    object_body: np.ndarray

    @property
    def sizes(self) -> dict[str, int]:
        """Model size counts, pinned by tests."""
        m = self.model
        return {
            "nbody": int(m.nbody),
            "nq": int(m.nq),
            "nv": int(m.nv),
            "nu": int(m.nu),
            "nflex": int(m.nflex),
            "nflexvert": int(m.nflexvert),
            "nflexelem": int(m.nflexelem),
            "ngeom": int(m.ngeom),
        }


def _fabric_xml(layout: Layout, config: FabricPlatformConfig, grid: FabricGrid) -> str:
    fab = config.fabric
    nx, ny = len(grid.xs), len(grid.ys)
    points = " ".join(f"{x:.6f} {y:.6f} 0" for y in grid.ys for x in grid.xs)
    elements = []
    for iy in range(ny - 1):
        for ix in range(nx - 1):
            a = iy * nx + ix
            b, c, d = a + 1, a + nx, a + nx + 1
            # alternate the diagonal so the mesh has no preferred shear direction
            if (ix + iy) % 2 == 0:
                elements += [a, b, d, a, d, c]
            else:
                elements += [a, b, c, b, d, c]
    area = float((grid.xs[-1] - grid.xs[0]) * (grid.ys[-1] - grid.ys[0]))
    mass = fab.areal_density_kg_m2 * area
    solref = f"{fab.contact_solref_timeconst_s:g} 1"
    friction = " ".join(f"{v:g}" for v in fab.friction)
    extent = max(layout.width_m, layout.height_m) + 2 * fab.margin_m
    cam_dist = 0.95 * extent + 0.35
    rest = config.rest_height_m
    return f"""
<mujoco model="mantagrid-{layout.grid}">
  <compiler angle="radian"/>
  <option timestep="{config.timestep_s:g}" integrator="discrete" solver="CG"
          iterations="{config.solver_iterations}" tolerance="{config.solver_tolerance:g}"
          cone="pyramidal"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="2048"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".82 .84 .86" rgb2=".74 .76 .78"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0"/>
  </asset>
  <worldbody>
    <light pos="0 0 {rest + 3:.3f}" dir="0 0 -1" diffuse=".8 .8 .8"/>
    <geom name="floor" type="plane" size="{extent:.3f} {extent:.3f} 0.05" material="floor"
          contype="{_FLOOR_BITS}" conaffinity="{_FLOOR_BITS}"/>
    <camera name="overview" pos="0 {-cam_dist:.3f} {rest + cam_dist:.3f}"
            xyaxes="1 0 0 0 0.7071 0.7071"/>
    <camera name="top" pos="0 0 {rest + 1.2 * extent + 0.4:.3f}" xyaxes="1 0 0 0 1 0"/>
    <flexcomp name="{FABRIC_NAME}" type="direct" dim="2" pos="0 0 {rest:g}"
              point="{points}" element="{" ".join(map(str, elements))}"
              radius="{fab.radius_m:g}" mass="{mass:.6f}" rgba=".2 .45 .75 1">
      <contact selfcollide="none" condim="3" solref="{solref}" friction="{friction}"
               contype="{_FABRIC_BITS}" conaffinity="{_FABRIC_BITS}"/>
      <elasticity young="{fab.young_pa:g}" poisson="{fab.poisson:g}"
                  thickness="{fab.thickness_m:g}" damping="{fab.damping:g}"
                  elastic2d="stretch"/>
    </flexcomp>
  </worldbody>
</mujoco>
"""


def _add_actuators(spec: mujoco.MjSpec, layout: Layout, config: FabricPlatformConfig) -> None:
    act = config.actuator
    rest = config.rest_height_m
    kv = 2.0 * act.damping_ratio * math.sqrt(act.kp_n_per_m * act.carriage_mass_kg)
    for a in range(layout.n_actuators):
        x, y = layout.actuator_xy(a)
        body = spec.worldbody.add_body(name=actuator_body_name(a), pos=[x, y, rest])
        joint = body.add_joint(
            name=f"{actuator_body_name(a)}_slide",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0, 0, 1],
            range=[-config.stroke_m, config.stroke_m],
        )
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        # carriage and rod: visual only, never collide
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[0.012, rest / 2, 0],
            pos=[0, 0, -rest / 2 - 0.015],
            rgba=[0.35, 0.35, 0.38, 1],
            contype=0,
            conaffinity=0,
            mass=act.carriage_mass_kg,
        )
        motor = spec.add_actuator(
            name=f"{actuator_body_name(a)}_servo",
            target=joint.name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
        )
        motor.set_to_position(kp=act.kp_n_per_m, kv=kv, timeconst=act.timeconst_s)
        motor.ctrlrange = [-config.stroke_m, config.stroke_m]
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def add_object(spec: mujoco.MjSpec, obj: ObjectSpec, index: int) -> mujoco.MjsGeom:
    """Add ``obj`` as a free body with the catalogue's shape, mass and friction; the
    body is parked far from the platform until a reset puts it in place."""
    # parked far from the platform until reset() puts it in place
    body = spec.worldbody.add_body(name=object_body_name(obj.name), pos=[100.0 + 5 * index, 0, 1])
    body.add_freejoint(name=f"{object_body_name(obj.name)}_free")
    geom_type = {
        "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
        "box": mujoco.mjtGeom.mjGEOM_BOX,
        "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
        "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    }[obj.shape]
    size = list(obj.size) + [0.0] * (3 - len(obj.size))
    quat = [1.0, 0.0, 0.0, 0.0]
    if obj.shape == "cylinder" and obj.lying:
        quat = [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0]  # axis along x
    colour = {
        "sphere": [0.9, 0.3, 0.2, 1],
        "box": [0.95, 0.75, 0.2, 1],
        "cylinder": [0.3, 0.7, 0.3, 1],
        "ellipsoid": [0.95, 0.9, 0.8, 1],
    }[obj.shape]
    return body.add_geom(
        name=f"{object_body_name(obj.name)}_geom",
        type=geom_type,
        size=size,
        quat=quat,
        mass=obj.mass_kg,
        friction=list(obj.friction),
        condim=6,
        solref=[0.004, 1.0],
        contype=_OBJECT_BITS,
        conaffinity=_OBJECT_BITS,
        rgba=colour,
    )


def build_spec(
    layout: Layout, config: FabricPlatformConfig, objects: Sequence[ObjectSpec] = ()
) -> tuple[mujoco.MjSpec, FabricGrid]:
    """The model as an editable MjSpec (not compiled)."""
    grid = fabric_grid(layout, config.fabric.cells_per_module, config.fabric.margin_m)
    spec = mujoco.MjSpec.from_string(_fabric_xml(layout, config, grid))
    _add_actuators(spec, layout, config)
    flex = spec.flexes[0]
    vertbody = list(flex.vertbody)
    replaced = []
    for a in range(layout.n_actuators):
        vertex = grid.nearest_vertex(*layout.actuator_xy(a))
        replaced.append(vertbody[vertex])
        vertbody[vertex] = actuator_body_name(a)
    flex.vertbody = vertbody
    # only now delete the vertex bodies: deleting one the flex still references deletes the
    # whole sheet (DESIGN §5)
    for name in replaced:
        spec.delete(spec.body(name))
    for index, obj in enumerate(objects):
        add_object(spec, obj, index)
    return spec, grid


def build_model(
    layout: Layout, config: FabricPlatformConfig | None = None, objects: Sequence[ObjectSpec] = ()
) -> BuiltModel:
    """Compile the platform model and collect the indices the simulator needs."""
    config = config or FabricPlatformConfig()
    spec, grid = build_spec(layout, config, objects)
    model = spec.compile()
    actuator_qpos, actuator_dof, actuator_ctrl = [], [], []
    for a in range(layout.n_actuators):
        joint = model.joint(f"{actuator_body_name(a)}_slide")
        actuator_qpos.append(int(joint.qposadr[0]))
        actuator_dof.append(int(joint.dofadr[0]))
        actuator_ctrl.append(int(model.actuator(f"{actuator_body_name(a)}_servo").id))
    object_qpos, object_dof, object_body = [], [], []
    for obj in objects:
        joint = model.joint(f"{object_body_name(obj.name)}_free")
        object_qpos.append(int(joint.qposadr[0]))
        object_dof.append(int(joint.dofadr[0]))
        object_body.append(int(model.body(object_body_name(obj.name)).id))
    return BuiltModel(
        model=model,
        layout=layout,
        config=config,
        objects=tuple(objects),
        grid=grid,
        actuator_qpos=np.array(actuator_qpos, dtype=int),
        actuator_dof=np.array(actuator_dof, dtype=int),
        actuator_ctrl=np.array(actuator_ctrl, dtype=int),
        object_qpos=np.array(object_qpos, dtype=int),
        object_dof=np.array(object_dof, dtype=int),
        object_body=np.array(object_body, dtype=int),
    )

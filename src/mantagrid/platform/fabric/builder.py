"""Build the MuJoCo model of a platform: layout + fabric settings + objects -> MjModel.

Building is kept apart from stepping (dm_control / MjSpec style). The model holds:

- one actuator body per actuator at ``(x_i, y_i, rest_height)`` on a vertical slide joint
  limited to the stroke, driven by a position actuator (``ctrlrange`` = stroke) behind a
  first-order command filter;
- one fabric sheet (a ``flex``, 2-D triangles, elastic membrane; :mod:`.sheet`: the
  paper's draped cloth, built on its drape so that it starts at rest, or the first, taut
  sheet) with a vertex on every actuator. The flex is written out directly: a body on
  three slide joints for every free vertex, and the actuator's own body for every held
  vertex, so the sheet is held exactly at the actuator tops and the free vertices hang
  between them. (It was a ``flexcomp`` whose held vertex bodies were then deleted one by
  one; each ``MjSpec.delete`` costs time in proportion to the whole spec, so building was
  quadratic in the grid: 16x16 took about 30 s. The model compiled is the same, array for
  array: ``tests/integration/test_fabric_model_reference.py``.)
- each object a free body with the catalogue's shape, mass and friction (condim 6, so rolling
  and torsional friction let objects come to rest);
- a floor far below (only objects collide with it) and an overview camera.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import FloatArray
from mantagrid.platform.fabric.config import DrapedSheet, FabricPlatformConfig, TautSheet
from mantagrid.platform.fabric.sheet import SheetMesh, sheet_mesh

FABRIC_NAME = "fabric"

# collision bits: 1 = fabric <-> objects, 2 = floor <-> objects
_FABRIC_BITS = 1
_FLOOR_BITS = 2
_OBJECT_BITS = _FABRIC_BITS | _FLOOR_BITS

_FLEXCOMP_INERTIABOX = 0.005
"""The default ``inertiabox`` of MuJoCo's ``flexcomp``, which first made the vertex bodies:
the taut sheet's vertices keep the inertia it gave them."""


def actuator_body_name(actuator: int) -> str:
    return f"actuator_{actuator}"


def object_body_name(name: str) -> str:
    return f"object_{name}"


@dataclass(frozen=True)
class BuiltModel:
    """A compiled model and the indices the simulator needs."""

    model: mujoco.MjModel
    layout: Layout
    config: FabricPlatformConfig
    objects: tuple[ObjectSpec, ...]
    sheet: SheetMesh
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


def _elasticity(sheet: DrapedSheet | TautSheet) -> str:
    elastic2d = sheet.elastic2d if isinstance(sheet, DrapedSheet) else "stretch"
    return (
        f'<elasticity young="{sheet.young_pa:g}" poisson="{sheet.poisson:g}" '
        f'thickness="{sheet.thickness_m:g}" damping="{sheet.damping:g}" elastic2d="{elastic2d}"/>'
    )


def _vertex_positions(mesh: SheetMesh, rest: float) -> FloatArray:
    """Where each sheet vertex starts (world frame): the mesh's points at the digits the
    sheet was always given to MuJoCo with (taut: 6 decimals, z = 0; draped: 7 decimals),
    raised by the rest height."""
    digits = 6 if mesh.kind == "taut" else 7
    points = np.array([[float(f"{v:.{digits}f}") for v in p] for p in mesh.points])
    if mesh.kind == "taut":  # as it always was (its results were made with these digits)
        points[:, 2] = 0.0
    points[:, 2] += float(f"{rest:g}")
    return points


def _vertex_bodies_xml(mesh: SheetMesh, rest: float, vertex_mass: float) -> tuple[str, list[str]]:
    """The sheet's free vertex bodies (each on three slide joints, as ``flexcomp`` made
    them) and the body of every vertex: the actuator's body where an actuator holds it."""
    held = {int(v): a for a, v in enumerate(mesh.actuator_vertices)}
    masses = mesh.masses
    bodies: list[str] = []
    vertbody: list[str] = []
    for vertex, (x, y, z) in enumerate(_vertex_positions(mesh, rest).tolist()):
        if vertex in held:
            vertbody.append(actuator_body_name(held[vertex]))
            continue
        name = f"{FABRIC_NAME}_{vertex}"
        vertbody.append(name)
        if masses is None:  # flexcomp's equal share and its inertia (digit for digit)
            mass = vertex_mass
            inertia = mass * (2.0 * _FLEXCOMP_INERTIABOX * _FLEXCOMP_INERTIABOX) / 3.0
        else:  # each vertex its share of the cloth
            mass = float(masses[vertex])
            inertia = mass * 1e-6
        diag = f"{inertia!r} {inertia!r} {inertia!r}"
        bodies.append(
            f'<body name="{name}" pos="{x!r} {y!r} {z!r}">'
            f'<inertial pos="0 0 0" mass="{mass!r}" diaginertia="{diag}"/>'
            '<joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>'
            '<joint type="slide" axis="0 0 1"/></body>'
        )
    return "\n    ".join(bodies), vertbody


def _fabric_xml(layout: Layout, config: FabricPlatformConfig, mesh: SheetMesh) -> str:
    """The scene and the sheet: its free vertex bodies and the flex over all vertices, the
    held ones on the actuator bodies (added by :func:`_add_actuators`), so no vertex body is
    ever made only to be deleted."""
    fab = config.fabric
    elements = " ".join(str(int(i)) for i in mesh.triangles.ravel())
    width, height = mesh.cloth_size_m
    mass = float(f"{fab.areal_density_kg_m2 * width * height:.6f}")
    rest = config.rest_height_m
    bodies, vertbody = _vertex_bodies_xml(mesh, rest, mass / mesh.n_vertices)
    solref = f"{fab.contact_solref_timeconst_s:g} 1"
    friction = " ".join(f"{v:g}" for v in fab.friction)
    margin = fab.margin_m if isinstance(fab, TautSheet) else 0.0
    extent = max(layout.width_m, layout.height_m) + 2 * margin
    cam_dist = 0.95 * extent + 0.35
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
    {bodies}
  </worldbody>
  <deformable>
    <flex name="{FABRIC_NAME}" dim="2" body="{" ".join(vertbody)}" element="{elements}"
          radius="{fab.radius_m:g}" rgba=".2 .45 .75 1">
      <contact selfcollide="none" condim="3" solref="{solref}" friction="{friction}"
               contype="{_FABRIC_BITS}" conaffinity="{_FABRIC_BITS}"/>
      {_elasticity(fab)}
    </flex>
  </deformable>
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


def add_object(
    spec: mujoco.MjSpec, obj: ObjectSpec, index: int, friction_scale: float = 1.0
) -> mujoco.MjsGeom:
    """Add ``obj`` as a free body with the catalogue's shape, mass and friction (times
    ``friction_scale``: the sheet's, on the draped sheet); the body is parked far from the
    platform until a reset puts it in place."""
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
        friction=[friction_scale * f for f in obj.friction],
        condim=6,
        solref=[0.004, 1.0],
        contype=_OBJECT_BITS,
        conaffinity=_OBJECT_BITS,
        rgba=colour,
    )


def build_spec(
    layout: Layout,
    config: FabricPlatformConfig,
    objects: Sequence[ObjectSpec] = (),
    progress: Callable[[str], None] | None = None,
) -> tuple[mujoco.MjSpec, SheetMesh]:
    """The model as an editable MjSpec (not compiled), and its sheet."""
    mesh = sheet_mesh(layout, config.fabric, progress)
    spec = mujoco.MjSpec.from_string(_fabric_xml(layout, config, mesh))
    _add_actuators(spec, layout, config)  # the flex's held vertices are these bodies
    sheet = config.fabric
    scale = sheet.object_friction_scale if isinstance(sheet, DrapedSheet) else 1.0
    for index, obj in enumerate(objects):
        add_object(spec, obj, index, scale)
    return spec, mesh


def _add_vertex_drag(model: mujoco.MjModel, mesh: SheetMesh, drag_per_s: float) -> None:
    """A drag -gamma m v on every free sheet vertex, as joint damping on the compiled model
    (MJCF rejects damping on flex vertex joints; MuJoCo's flex damping acts on stretching
    only and does not stop a slack sheet from swinging)."""
    held = set(int(v) for v in mesh.actuator_vertices)
    for vertex, body in enumerate(model.flex_vertbodyid):
        if vertex in held:
            continue
        start, count = model.body_dofadr[body], model.body_dofnum[body]
        model.dof_damping[start : start + count] = drag_per_s * model.body_mass[body]


def build_model(
    layout: Layout, config: FabricPlatformConfig | None = None, objects: Sequence[ObjectSpec] = ()
) -> BuiltModel:
    """Compile the platform model and collect the indices the simulator needs."""
    config = config or FabricPlatformConfig()
    spec, mesh = build_spec(layout, config, objects)
    model = spec.compile()
    if isinstance(config.fabric, DrapedSheet) and config.fabric.vertex_drag_per_s > 0:
        _add_vertex_drag(model, mesh, config.fabric.vertex_drag_per_s)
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
        sheet=mesh,
        actuator_qpos=np.array(actuator_qpos, dtype=int),
        actuator_dof=np.array(actuator_dof, dtype=int),
        actuator_ctrl=np.array(actuator_ctrl, dtype=int),
        object_qpos=np.array(object_qpos, dtype=int),
        object_dof=np.array(object_dof, dtype=int),
        object_body=np.array(object_body, dtype=int),
    )

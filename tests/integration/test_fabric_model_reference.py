"""The compiled fabric model is physically what it was: compared with reference fingerprints.

:func:`fingerprint` reads, from a compiled model, the counts, every body's place, mass and
inertia, the joints and DoFs, the sheet (its vertices' bodies, start positions, elements and
elastic parameters), the actuators, contacts and equality constraints. The references in
``tests/data/fabric-model/`` were taken from the builder as it was before it stopped making
and then deleting a vertex body under every actuator (``PYTHONPATH=src python
tests/integration/test_fabric_model_reference.py`` writes them again from the code on the
path: only do that for a deliberate change of the model, and say so in docs/architecture.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

import mujoco

from mantagrid.layout import Layout
from mantagrid.platform.fabric import BuiltModel, FabricPlatformConfig, build_model

pytestmark = pytest.mark.sim

DATA = Path(__file__).parents[1] / "data" / "fabric-model"
CASES = [(1, 1, "taut"), (1, 1, "draped"), (2, 2, "taut"), (2, 2, "draped")]
CELLS = 4
"""Cells per module of the reference models (both sheets)."""

COUNTS = ("nbody", "njnt", "nq", "nv", "nu", "ngeom", "nflex", "nflexvert", "nflexelem", "neq")
FIELDS = (
    "body_parentid",
    "body_pos",
    "body_quat",
    "body_mass",
    "body_inertia",
    "body_jntnum",
    "body_dofnum",
    "jnt_type",
    "jnt_axis",
    "jnt_bodyid",
    "jnt_limited",
    "jnt_range",
    "dof_damping",
    "dof_armature",
    "geom_type",
    "geom_size",
    "geom_bodyid",
    "geom_contype",
    "geom_conaffinity",
    "geom_friction",
    "flex_vertbodyid",
    "flex_elem",
    "flex_radius",
    "flex_friction",
    "flex_condim",
    "flex_contype",
    "flex_conaffinity",
    "flex_solref",
    "flex_selfcollide",
    "flex_damping",
    "flex_stiffness",
    "flex_edgestiffness",
    "flex_edgedamping",
    "flex_bending",
    "actuator_trnid",
    "actuator_gainprm",
    "actuator_biasprm",
    "actuator_dynprm",
    "actuator_ctrlrange",
    "eq_type",
    "eq_obj1id",
    "eq_obj2id",
    "eq_data",
)


def case_name(rows: int, cols: int, sheet: str) -> str:
    return f"{rows}x{cols}-{sheet}-c{CELLS}"


def build_case(rows: int, cols: int, sheet: str) -> BuiltModel:
    """The compiled model of a reference case."""
    # the draped reference is the paper's geometry before the fit (the stored reference)
    config = (
        FabricPlatformConfig.draped_uncalibrated()
        if sheet == "draped"
        else FabricPlatformConfig.for_sheet(sheet)
    )
    fabric = config.fabric.model_copy(update={"cells_per_module": CELLS})
    if sheet == "draped":  # the drag is set on the compiled model: check it survives
        fabric = fabric.model_copy(update={"vertex_drag_per_s": 2.0})
    return build_model(Layout(rows, cols), config.model_copy(update={"fabric": fabric}))


def fingerprint(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """The arrays that make ``model`` what it is physically."""
    out = {key: np.array(getattr(model, key)) for key in FIELDS}
    out["counts"] = np.array([getattr(model, key) for key in COUNTS])
    data = mujoco.MjData(model)
    mujoco.mj_fwdPosition(model, data)  # flexvert_xpos
    out["flexvert_xpos"] = np.array(data.flexvert_xpos)
    names = [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or "" for b in range(model.nbody)
    ]
    out["body_names"] = np.array(names)
    return out


CASE_IDS = [case_name(*case) for case in CASES]


@pytest.mark.parametrize(("rows", "cols", "sheet"), CASES, ids=CASE_IDS)
def test_model_matches_the_reference(rows: int, cols: int, sheet: str) -> None:
    reference = np.load(DATA / f"{case_name(rows, cols, sheet)}.npz")
    current = fingerprint(build_case(rows, cols, sheet).model)
    assert sorted(current) == sorted(reference.files)
    for key, value in current.items():
        expected = reference[key]
        assert value.shape == expected.shape, key
        if value.dtype.kind == "f":
            np.testing.assert_allclose(value, expected, rtol=1e-12, atol=1e-15, err_msg=key)
        else:
            np.testing.assert_array_equal(value, expected, err_msg=key)


@pytest.mark.parametrize(("rows", "cols", "sheet"), CASES, ids=CASE_IDS)
def test_every_actuator_holds_the_vertex_at_its_top(rows: int, cols: int, sheet: str) -> None:
    built = build_case(rows, cols, sheet)
    model, layout = built.model, built.layout
    data = mujoco.MjData(model)
    mujoco.mj_fwdPosition(model, data)  # flexvert_xpos
    held = {int(v): a for a, v in enumerate(built.sheet.actuator_vertices)}
    assert len(held) == layout.n_actuators  # one vertex each, no two actuators share one
    rest = built.config.rest_height_m
    for vertex, body in enumerate(model.flex_vertbodyid):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(body))
        if vertex in held:
            actuator = held[vertex]
            assert name == f"actuator_{actuator}"
            x, y = layout.actuator_xy(actuator)
            np.testing.assert_allclose(data.flexvert_xpos[vertex], [x, y, rest], atol=1e-6)
        else:  # a free vertex: its own body, three slide joints, its share of the mass
            assert name == f"fabric_{vertex}"
            assert model.body_jntnum[body] == 3
            assert model.body_mass[body] > 0.0


@pytest.mark.parametrize(("rows", "cols", "sheet"), CASES, ids=CASE_IDS)
def test_vertex_count_and_mass_from_first_principles(rows: int, cols: int, sheet: str) -> None:
    built = build_case(rows, cols, sheet)
    model, fabric = built.model, built.config.fabric
    margin_lines = 2 if sheet == "taut" else 0  # the taut sheet's margin: one line each side
    n_vertices = (CELLS * cols + 1 + margin_lines) * (CELLS * rows + 1 + margin_lines)
    n_act = (rows + 1) * (cols + 1)
    assert model.nflexvert == n_vertices
    assert model.nbody == 1 + (n_vertices - n_act) + n_act  # world, free vertices, actuators
    assert model.nv == 3 * (n_vertices - n_act) + n_act
    assert model.neq == 0  # the sheet is held by sharing bodies, not by constraints
    free = [
        int(b)
        for v, b in enumerate(model.flex_vertbodyid)
        if v not in set(int(a) for a in built.sheet.actuator_vertices)
    ]
    width, height = built.sheet.cloth_size_m
    cloth = fabric.areal_density_kg_m2 * width * height
    if sheet == "draped":  # every vertex its share of the cloth; the held shares ride along
        masses = built.sheet.masses
        assert masses is not None
        assert masses.sum() == pytest.approx(cloth, rel=1e-12)
        held_share = sum(float(masses[v]) for v in built.sheet.actuator_vertices)
        assert model.body_mass[free].sum() == pytest.approx(cloth - held_share, rel=1e-9)
    else:  # flexcomp's equal shares of the cloth (to 6 decimals) over all vertices
        share = round(cloth, 6) / n_vertices
        np.testing.assert_allclose(model.body_mass[free], share, rtol=1e-12)


def test_building_deletes_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """The builder makes only the bodies the model keeps: deleting a body from an MjSpec
    costs time in proportion to the whole spec, so deleting one per actuator made building
    quadratic in the grid (over 60 s at 16x16)."""
    deleted: list[object] = []
    monkeypatch.setattr(mujoco.MjSpec, "delete", lambda self, element: deleted.append(element))
    built = build_case(2, 2, "taut")
    assert built.model.nflexvert == (2 * CELLS + 3) ** 2
    assert deleted == []


def main() -> None:
    DATA.mkdir(parents=True, exist_ok=True)
    for rows, cols, sheet in CASES:
        built = build_case(rows, cols, sheet)
        path = DATA / f"{case_name(rows, cols, sheet)}.npz"
        np.savez_compressed(path, **fingerprint(built.model))
        print(path, file=sys.stderr)


if __name__ == "__main__":
    main()

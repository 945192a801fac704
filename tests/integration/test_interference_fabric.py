"""Shared-actuator interference on the simulated 2x2 fabric (experiment ``interference``).

What is asserted was measured to hold for seeds 0, 1 and 2 (docs/interference.md); the tests
run seed 0 to stay around a minute.

* Target reaching (a tour of M0 along its axes, 0.1 m) with a passive sphere on M2: the
  sphere sits in the sag of its module and barely moves (RMSE_xy 0.6 mm without compensation,
  0.9 mm with ``level``), so *neither* ``level`` nor ``stabilise`` reduces its RMSE here: we
  do not assert the paper's reduction. The paper's ``stabilise`` (+0.15 m) tilts M2 so much
  that the sphere leaves it (RMSE 0.42-0.46 m in every seed).
* The far tour (0.18 m): the edge-adjacent sphere moves about ten times more than the
  diagonal one (RMSE 4.9-5.5 mm against 0.5 mm), and ``level`` cuts the adjacent one to
  1.7-2.2 mm.
* Opposite passing with a 0.15 m slope: without compensation the sphere leaves the platform
  (every seed); ``level`` keeps it within about 1 cm.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

pytest.importorskip("mujoco")

from mantagrid.experiments.interference import run_trial
from mantagrid.experiments.trials import Trial

pytestmark = pytest.mark.sim


def _run(tmp_path: Path, scenario: str, strategy: str, seed: int = 0) -> dict[str, Any]:
    # the taut sheet's interference (the draped sheet's: docs/results/draped-calibrated)
    params = {"scenario": scenario, "object": "sphere", "strategy": strategy, "fabric": "taut"}
    return run_trial(Trial(f"{scenario}-{strategy}", params, seed), tmp_path)


def test_target_reaching_beside_a_passive_sphere(tmp_path: Path) -> None:
    none = _run(tmp_path, "target_adjacent", "none")
    level = _run(tmp_path, "target_adjacent", "level")
    stabilise = _run(tmp_path, "target_adjacent", "stabilise")
    assert none["active_outcomes"] == ["reached"]
    # the sag of the passive module holds the sphere: millimetres, with or without level
    for row in (none, level):
        assert not row["lost"]
        assert row["rmse"] < 0.005 and row["d_max"] < 0.01
    # the paper's fixed raise of M2's free actuators (+0.15 m) rolls the sphere out of M2
    assert stabilise["lost"] and stabilise["rmse"] > 0.1
    # the strategy is recorded in the run folder's config
    config = yaml.safe_load((Path(stabilise["run_dir"]) / "config.yaml").read_text())
    assert config["compensation"]["strategy"] == "stabilise"
    assert config["compensation"]["height_m"] == pytest.approx(0.15)


def test_opposite_passing_loses_the_sphere_unless_compensated(tmp_path: Path) -> None:
    none = _run(tmp_path, "passing_opposite_h0.15", "none")
    level = _run(tmp_path, "passing_opposite_h0.15", "level")
    assert none["lost"] and none["off_platform"]
    assert not level["lost"]
    assert level["rmse"] is not None and level["rmse"] < 0.01 and level["d_max"] < 0.03


def test_the_far_tour_disturbs_the_edge_adjacent_module_more_than_the_diagonal(
    tmp_path: Path,
) -> None:
    adjacent = _run(tmp_path, "target_adjacent_far", "none")
    diagonal = _run(tmp_path, "target_diagonal_far", "none")
    level = _run(tmp_path, "target_adjacent_far", "level")
    for row in (adjacent, diagonal, level):
        assert row["active_outcomes"] == ["reached"] and not row["lost"]
    # two shared actuators against one (sqrt(2) the planar slope), and the sag well on top
    assert adjacent["rmse"] > 3 * diagonal["rmse"]
    assert level["rmse"] < 0.6 * adjacent["rmse"]

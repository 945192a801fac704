"""The reach suite's tasks and figures: drawn the same from a seed, inside the rules (start
clear of its module's edges, target 5 cm inside, objects within the catalogue's range), and
the figures (success, median and p95 times, failures) computed right on known rows."""

from __future__ import annotations

import pytest

from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.reach_suite import EXPERIMENT
from mantagrid.experiments.reach_suite.summary import by, figures
from mantagrid.experiments.reach_suite.tasks import (
    GRIDS,
    MASS_RANGE_KG,
    START_CLEARANCE_M,
    TARGET_INSET_M,
    draw_tasks,
)
from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE, resolve_object


def _inset(layout: Layout, point: tuple[float, float]) -> float:
    """How far ``point`` is inside its module (to the nearest edge)."""
    cx, cy = layout.module_center(layout.module_of(*point))
    half = layout.pitch_m / 2
    return half - max(abs(point[0] - cx), abs(point[1] - cy))


def test_the_same_seed_draws_the_same_tasks_and_another_seed_others() -> None:
    assert draw_tasks(30, 7) == draw_tasks(30, 7)
    assert draw_tasks(30, 7) != draw_tasks(30, 8)


def test_every_task_keeps_the_suite_rules() -> None:
    tasks = draw_tasks(300, 2026)
    assert {t.grid for t in tasks} == set(GRIDS)
    custom = [t for t in tasks if t.object_label.startswith("custom-")]
    assert 0.2 < len(custom) / len(tasks) < 0.45
    assert {t.object_label for t in tasks} >= set(CATALOGUE)
    catalogue_masses = [s.mass_kg for s in CATALOGUE.values()]
    for task in tasks:
        layout = Layout.from_grid(task.grid)
        spec = resolve_object(task.object_spec)
        assert _inset(layout, task.start) >= spec.footprint_radius_m + START_CLEARANCE_M - 1e-4
        assert _inset(layout, task.target) >= TARGET_INSET_M - 1e-4
        assert min(catalogue_masses) <= spec.mass_kg <= max(catalogue_masses)
        if task.object_label.startswith("custom-"):
            assert MASS_RANGE_KG[0] <= spec.mass_kg <= MASS_RANGE_KG[1]
        rows, cols = layout.module_rc(layout.module_of(*task.start))
        target_rc = layout.module_rc(layout.module_of(*task.target))
        assert task.hops == abs(rows - target_rc[0]) + abs(cols - target_rc[1])


def test_the_trials_follow_the_options() -> None:
    assert len(EXPERIMENT.trials(ExperimentOptions(quick=True, backend="surface"))) == 12
    only = EXPERIMENT.trials(ExperimentOptions(repeats=20, grid="3x3", backend="surface"))
    assert len(only) == 20 and {t.params["grid"] for t in only} == {"3x3"}
    assert all(t.key.startswith("surface-") and t.params["mode"] == "closed-loop" for t in only)
    assert len({t.key for t in only}) == 20


def _row(obj: str, success: bool, time_s: float, error: float, outcome: str) -> dict[str, object]:
    return {
        "object": obj,
        "success": success,
        "time_s": time_s,
        "final_error_m": error,
        "outcome": outcome,
    }


def test_the_figures_of_known_rows() -> None:
    rows = [
        _row("sphere", True, 10.0, 0.01, "reached"),
        _row("sphere", True, 20.0, 0.02, "reached"),
        _row("sphere", True, 30.0, 0.02, "reached"),
        _row("puck", False, 90.0, 0.30, "lost"),
        _row("puck", False, 55.0, 0.05, "timeout"),
    ]
    all_rows = figures(rows)
    assert all_rows["tasks"] == 5 and all_rows["reached"] == 3
    assert all_rows["success_rate"] == pytest.approx(0.6)
    assert all_rows["median_time_s"] == pytest.approx(20.0)  # of the reached only
    assert all_rows["p95_time_s"] == pytest.approx(29.0)  # numpy's linear interpolation
    assert all_rows["median_final_error_m"] == pytest.approx(0.02)
    assert all_rows["failures"] == "lost 1, timeout 1"
    per = {r["object"]: r for r in by(rows, "object")}
    assert per["puck"]["success_rate"] == 0.0 and per["puck"]["median_time_s"] is None
    assert per["sphere"]["failures"] == "—"


def test_a_draw_seed_draws_other_tasks_and_says_so_in_the_command() -> None:
    own = EXPERIMENT.trials(ExperimentOptions(repeats=5))
    held_out_options = ExperimentOptions(repeats=5, draw_seed=7)
    held_out = EXPERIMENT.trials(held_out_options)
    assert [t.params["target"] for t in own] != [t.params["target"] for t in held_out]
    assert held_out == EXPERIMENT.trials(held_out_options)  # the same seed: the same tasks
    assert EXPERIMENT.command(held_out_options).endswith("--draw-seed 7")
    assert "--draw-seed" not in EXPERIMENT.command(ExperimentOptions(repeats=5))

"""The experiment runner (resumable rows, tables) and the metrics, on synthetic data."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mantagrid.errors import ExperimentError
from mantagrid.experiments import get_experiment
from mantagrid.experiments.interference.scenarios import PAPER_SCENARIOS, SCENARIOS
from mantagrid.experiments.passing import positional_deviation, resample
from mantagrid.experiments.reference import paper_reference
from mantagrid.experiments.runner import run_trials
from mantagrid.experiments.tables import markdown_table, mean, write_table
from mantagrid.experiments.trials import Trial
from mantagrid.objects import get_object

CALLS: list[str] = []


def _square(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    CALLS.append(trial.key)
    return {"x": trial.params["x"], "x2": trial.params["x"] ** 2}


def test_rows_are_cached_and_a_cut_off_sweep_resumes(tmp_path: Path) -> None:
    CALLS.clear()
    trials = [Trial(f"t{i}", {"x": i}, seed=i) for i in range(4)]
    rows = run_trials(trials[:2], _square, tmp_path, show_progress=False)
    assert CALLS == ["t0", "t1"]
    rows = run_trials(trials, _square, tmp_path, show_progress=False)
    assert CALLS == ["t0", "t1", "t2", "t3"]  # only the missing trials ran
    assert [r["x2"] for r in rows] == [0, 1, 4, 9]
    assert [r["trial"] for r in rows] == ["t0", "t1", "t2", "t3"]
    stored = json.loads((tmp_path / "rows" / "t3.json").read_text())
    assert stored == {"trial": "t3", "seed": 3, "x": 3, "x2": 9}


def test_a_row_stored_under_another_definition_or_seed_runs_again(tmp_path: Path) -> None:
    CALLS.clear()
    run_trials([Trial("t", {"x": 2}, 0, "scenario-v1")], _square, tmp_path, show_progress=False)
    run_trials([Trial("t", {"x": 2}, 0, "scenario-v1")], _square, tmp_path, show_progress=False)
    assert CALLS == ["t"]  # same definition: the stored row is used
    run_trials([Trial("t", {"x": 2}, 0, "scenario-v2")], _square, tmp_path, show_progress=False)
    assert CALLS == ["t", "t"]  # the scenario changed: the stale row is replaced
    assert json.loads((tmp_path / "rows" / "t.json").read_text())["definition"] == "scenario-v2"
    run_trials([Trial("t", {"x": 2}, 1, "scenario-v2")], _square, tmp_path, show_progress=False)
    assert CALLS == ["t", "t", "t"]  # another seed
    run_trials([Trial("t", {"x": 2}, 1, "scenario-v2")], _square, tmp_path, show_progress=False)
    assert CALLS == ["t", "t", "t"]


def test_duplicate_trial_keys_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ExperimentError, match="unique"):
        run_trials([Trial("a", {}), Trial("a", {})], _square, tmp_path, show_progress=False)


def test_tables_in_markdown_and_csv(tmp_path: Path) -> None:
    rows = [{"a": 1, "b": 0.123456, "c": None, "d": True}]
    md, csv_path, table = write_table(
        tmp_path, "t", ["a", "b", "c", "d"], rows, title="T", command="mantagrid x"
    )
    assert table == markdown_table(["a", "b", "c", "d"], rows)
    assert "| 1 | 0.123 | — | yes |" in md.read_text()
    assert "`mantagrid x`" in md.read_text()
    assert csv_path.read_text().splitlines() == ["a,b,c,d", "1,0.123456,,True"]


def test_mean_skips_missing_values() -> None:
    assert mean([1.0, None, 3.0, float("nan")]) == 2.0
    assert mean([None]) is None


def _named_objects(entry: object) -> list[str]:
    """Every name under an ``objects`` key, at any depth of the reference."""
    if isinstance(entry, dict):
        found = list(entry.get("objects", [])) if isinstance(entry.get("objects"), list) else []
        return found + [name for value in entry.values() for name in _named_objects(value)]
    return []


def test_the_packaged_paper_reference_agrees_with_the_code_that_quotes_it() -> None:
    ref = paper_reference()  # read from the installed package, not from the source tree
    # Table I is transcribed twice, in the reference and in the catalogue: the masses agree
    # (the paper's names, such as "disk", are catalogue aliases)
    for name, entry in ref["objects"].items():
        assert get_object(name).mass_kg * 1000 == pytest.approx(entry["mass_g"]), name
    named = _named_objects(ref["experiments"])
    assert named and all(get_object(name) for name in named)
    # Table II: one row per (paper scenario, passive object) of the interference experiment
    rows = [(row["scenario"], row["object"]) for row in ref["interference"]["rows"]]
    assert len(set(rows)) == len(rows)
    scenarios = {SCENARIOS[key].paper_row: SCENARIOS[key] for key in PAPER_SCENARIOS}
    assert {scenario for scenario, _ in rows} == set(scenarios)
    for scenario, obj in rows:
        assert obj in scenarios[scenario].objects, (scenario, obj)


def test_resample_is_uniform_in_arc_length() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pts = resample(path, 5)
    assert pts is not None
    np.testing.assert_allclose(pts, [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]])
    assert resample(np.zeros((3, 2))) is None


def test_positional_deviation_of_parallel_paths() -> None:
    """Two straight paths 2 cm apart: each is 1 cm from their mean path."""
    xs = np.linspace(0, 0.5, 20)
    a = np.column_stack([xs, np.zeros_like(xs)])
    b = np.column_stack([xs, np.full_like(xs, 0.02)])
    assert positional_deviation([a, b]) == pytest.approx(0.01)
    assert positional_deviation([a, a.copy()]) == pytest.approx(0.0)
    assert positional_deviation([a]) is None


def test_unknown_experiment() -> None:
    with pytest.raises(ExperimentError, match="available"):
        get_experiment("nope")

"""The reproduction's plan: the full run is the experiments as docs/results made them, the
quick run a subset of the same trials, and a bad part name is refused before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from mantagrid.errors import ConfigError
from mantagrid.experiments.runner import row_path
from mantagrid.reproduce.plan import PARTS, QUICK_SUBSETS, RunSettings, plan

DOCS = Path(__file__).resolve().parents[2] / "docs" / "results" / "taut"
"""The taut sheet's full tables (the draped default's are in docs/results/draped-calibrated,
made with the fitted sheet's file)."""


def test_the_full_plan_runs_every_experiment_as_docs_results_made_it(tmp_path: Path) -> None:
    parts = plan(RunSettings(out_dir=tmp_path, jobs=2, fabric="taut"))
    assert [p.part.name for p in parts] == [p.name for p in PARTS]
    for planned in parts:
        made_by = (DOCS / planned.part.name).glob("*.md")
        lines = {line for f in made_by for line in f.read_text().splitlines()}
        command = f"Made by `{planned.experiment.command(planned.options)}`."
        assert command in lines, planned.part.name
        assert planned.command.endswith(f"--out {tmp_path / planned.part.name} --jobs 2")
        # every row of docs/results is a trial of the plan (same key), and the other way round
        trials = planned.experiment.trials(planned.options)
        keys = {row_path(tmp_path, t.key).stem for t in trials}
        stored = {f.stem for f in (DOCS / planned.part.name / "rows").glob("*.json")}
        assert keys == stored, planned.part.name


def test_the_quick_plan_is_a_subset_of_the_full_trials(tmp_path: Path) -> None:
    full = {p.part.name: p for p in plan(RunSettings(out_dir=tmp_path))}
    quick = plan(RunSettings(out_dir=tmp_path, quick=True, jobs=2))
    assert {p.part.name for p in quick} == set(QUICK_SUBSETS) == set(full)
    total = 0
    for planned in quick:
        trials = [repr(t) for t in planned.experiment.trials(planned.options)]
        options = planned.options
        if QUICK_SUBSETS[planned.part.name].variant:  # the experiment's own --quick trials
            options = options.model_copy(update={"quick": True})
        everything = [repr(t) for t in full[planned.part.name].experiment.trials(options)]
        assert trials and set(trials) <= set(everything), planned.part.name  # key, seed, def
        assert len(set(trials)) == len(trials)
        total += len(trials)
        assert planned.command == (
            f"mantagrid reproduce --quick --part {planned.part.name} --jobs 2 --out {tmp_path}"
        )
    assert total == 38


def test_the_quick_run_starts_with_the_longest_trials(tmp_path: Path) -> None:
    quick = {p.part.name: p for p in plan(RunSettings(out_dir=tmp_path, quick=True))}
    target = quick["target-reaching"]
    objects = [t.params["object"] for t in target.experiment.trials(target.options)]
    assert objects == ["cylinder", "puck", "cube", "dice", "sphere", "apple", "egg"]
    directional = quick["directional-closed-loop"]
    assert {t.params["cycles"] for t in directional.experiment.trials(directional.options)} == {1}


def test_only_the_parts_asked_for_and_a_bad_part_refused(tmp_path: Path) -> None:
    parts = plan(RunSettings(out_dir=tmp_path, parts=("multi-object",), backend="surface"))
    assert [p.part.name for p in parts] == ["multi-object"]
    assert all(t.key.startswith("surface-") for t in parts[0].experiment.trials(parts[0].options))
    with pytest.raises(ConfigError, match="--part nope: no such part"):
        plan(RunSettings(out_dir=tmp_path, parts=("nope",)))


@pytest.mark.parametrize(
    "name, folder",
    [
        ("interference", "interference-surface"),
        ("multi-object", "multi-object-surface"),
        ("reach-suite", "reach-suite-surface"),
    ],
)
def test_the_taut_surfaces_tables_are_fresh_rows_of_their_commands(name: str, folder: str) -> None:
    """The surface's tables made before its default became the draped sheet's were moved to
    docs/results/taut/ and keyed ``surface-taut-``: every row there is a stored, fresh row
    (same key, seed and definition) of ``--backend surface --fabric taut``, and the table
    names that command."""
    from mantagrid.experiments import get_experiment
    from mantagrid.experiments.options import ExperimentOptions
    from mantagrid.experiments.rows import stored_row

    experiment = get_experiment(name)
    options = ExperimentOptions(backend="surface", fabric="taut")
    out = DOCS / folder
    lines = {line for f in out.glob("*.md") for line in f.read_text().splitlines()}
    assert f"Made by `{experiment.command(options)}`." in lines
    trials = experiment.trials(options)
    stored = {f.stem for f in (out / "rows").glob("*.json")}
    assert {row_path(out, t.key).stem for t in trials} == stored
    stale = [t.key for t in trials if stored_row(out, t) is None]
    assert not stale, stale[:5]

"""Trials on other physics: keys, params and definitions that keep rows apart."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import experiment_command
from mantagrid.experiments.trials import Trial, on_backend, trial_backend_options

TRIALS = [Trial("a", {"object": "sphere"}, 0, "def")]


@pytest.mark.sim  # the fabric config's fingerprint imports the backend
def test_the_default_sheet_keeps_the_keys_and_the_taut_one_is_kept_apart() -> None:
    (draped,) = on_backend(TRIALS, "fabric", "draped")
    (taut,) = on_backend(TRIALS, "fabric", "taut")
    assert draped.key == "a" and trial_backend_options(draped) == {}
    assert taut.key == "taut-a" and trial_backend_options(taut) == {"fabric": "taut"}
    assert taut.definition != draped.definition  # other physics: stored rows run again


@pytest.mark.sim
def test_a_fabric_config_file_goes_into_the_params_and_its_hash_into_key_and_definition(
    tmp_path: Path,
) -> None:
    soft, stiff = tmp_path / "soft.yaml", tmp_path / "stiff.yaml"
    soft.write_text(yaml.safe_dump({"fabric": {"kind": "draped", "young_pa": 5e4}}))
    stiff.write_text(yaml.safe_dump({"fabric": {"kind": "draped", "young_pa": 5e5}}))
    (on_soft,) = on_backend(TRIALS, "fabric", "taut", soft)
    (on_stiff,) = on_backend(TRIALS, "fabric", "taut", stiff)
    assert on_soft.key.startswith("cfg-") and on_soft.key.endswith("-a")
    assert on_soft.key != on_stiff.key and on_soft.definition != on_stiff.definition
    config = trial_backend_options(on_soft)["config"]
    assert config["fabric"]["young_pa"] == 5e4 and config["fabric"]["kind"] == "draped"
    assert on_soft.params["object"] == "sphere"


def test_the_reproducing_command_names_every_option_that_changes_the_rows(tmp_path: Path) -> None:
    path = tmp_path / "cal.yaml"
    options = ExperimentOptions(repeats=1, fabric_config=path, quick=True)
    assert experiment_command("interference", options) == (
        f"mantagrid experiment interference --quick --repeats 1 --fabric-config {path}"
    )
    assert experiment_command("passing", ExperimentOptions(fabric="taut")) == (
        "mantagrid experiment passing --fabric taut"
    )
    assert experiment_command("passing", ExperimentOptions()) == "mantagrid experiment passing"


@pytest.mark.sim  # the fabric's fingerprint imports the backend
def test_directional_quick_rows_are_not_taken_for_full_ones() -> None:
    """The quick directional trials trace one cycle of the square, the full ones two, under
    the same keys: a row of the one must not be reused for the other."""
    from mantagrid.experiments.directional import EXPERIMENT

    full = {t.key: t for t in EXPERIMENT.trials(ExperimentOptions())}
    quick = EXPERIMENT.trials(ExperimentOptions(quick=True))
    assert quick and all(t.key in full for t in quick)
    for trial in quick:
        assert trial.params["cycles"] != full[trial.key].params["cycles"]
        assert trial.definition != full[trial.key].definition


@pytest.mark.sim
def test_surface_validation_on_a_fabric_config_keeps_its_fabric_rows_apart(tmp_path: Path) -> None:
    """``surface validate --fabric-config FILE``: the fabric trials carry the file's whole
    config and its hash (key and definition) and the draped sheet's tuning hash; against a
    draped sheet the surface trials run the surface's draped parameters and tuning, under
    keys of their own."""
    from mantagrid.experiments.surface_validation import EXPERIMENT
    from mantagrid.experiments.trials import sheet_of, tuning_digest

    path = tmp_path / "fitted.yaml"
    path.write_text(yaml.safe_dump({"fabric": {"kind": "draped", "slack_ratio": 1.3}}))
    plain = {t.key: t for t in EXPERIMENT.trials(ExperimentOptions(quick=True, fabric="taut"))}
    on_file = EXPERIMENT.trials(ExperimentOptions(quick=True, fabric_config=path))
    assert len(on_file) == len(plain)
    for trial in on_file:
        if trial.params["backend"] == "surface":
            assert trial.key.startswith("surface-draped-") and trial.key not in plain
            taut = plain[trial.key.replace("surface-draped-", "surface-")]
            assert trial.params == {**taut.params, "fabric": "draped"}
            assert sheet_of(trial.params) == "draped"
            assert trial.definition != taut.definition
            assert trial_backend_options(trial) == {"fabric": "draped"}
            continue
        assert trial.key.startswith("fabric-cfg-") and trial.key not in plain
        assert trial.params["fabric_config"]["fabric"]["slack_ratio"] == 1.3
        assert sheet_of(trial.params) == "draped"
        assert trial.definition.endswith(tuning_digest(trial.params))
        assert trial_backend_options(trial)["config"] == trial.params["fabric_config"]
    assert EXPERIMENT.command(ExperimentOptions(quick=True, fabric_config=path)) == (
        f"mantagrid surface validate --quick --fabric-config {path}"
    )


def test_surface_trials_run_the_surface_of_the_default_sheet_unless_told() -> None:
    """The surface backend runs the parameters fitted to the fabric's default (draped) sheet,
    with that sheet's control tuning; ``--fabric taut`` gives the taut sheet's surface under
    keys of their own, so the two sets of rows never mix."""
    from mantagrid.experiments.trials import platform_fingerprint, sheet_of, tuning_digest

    (default,) = on_backend(TRIALS, "surface", tuned=True)
    (taut,) = on_backend(TRIALS, "surface", "taut", tuned=True)
    assert default.key == "surface-a" and taut.key == "surface-taut-a"
    assert trial_backend_options(default) == {}
    assert trial_backend_options(taut) == {"fabric": "taut"}
    assert sheet_of(default.params) == "draped" and sheet_of(taut.params) == "taut"
    assert platform_fingerprint("surface", "draped") in default.definition
    assert platform_fingerprint("surface", "taut") in taut.definition
    assert platform_fingerprint("surface", "taut") != platform_fingerprint("surface", "draped")
    assert tuning_digest(default.params) and not tuning_digest(taut.params)


@pytest.mark.sim
def test_surface_validation_with_a_surface_config_runs_those_parameters(tmp_path: Path) -> None:
    """``surface validate --surface-config FILE``: the surface trials carry the file's whole
    parameters (key and definition from their hash), are built from them, and run the
    tuning of the sheet they stand for; the fabric trials are those without the option."""
    from mantagrid.experiments.surface_validation import EXPERIMENT
    from mantagrid.experiments.trials import sheet_of, trial_platform
    from mantagrid.layout import Layout
    from mantagrid.surface.params import save_params, sheet_params

    params = sheet_params("draped").model_copy(update={"cloth_carry_gain": 0.2})
    path = save_params(params, tmp_path / "carry.yaml")
    plain = {t.key: t for t in EXPERIMENT.trials(ExperimentOptions(quick=True))}
    with_file = EXPERIMENT.trials(ExperimentOptions(quick=True, surface_config=path))
    assert len(with_file) == len(plain)
    surface = [t for t in with_file if t.params["backend"] == "surface"]
    assert surface
    for trial in with_file:
        if trial.params["backend"] == "fabric":
            assert trial == plain[trial.key]
            continue
        assert trial.key.startswith("surface-cfg-") and trial.key not in plain
        assert trial.params["surface_config"]["cloth_carry_gain"] == 0.2
        assert sheet_of(trial.params) == "draped"
        assert trial_backend_options(trial) == {"config": trial.params["surface_config"]}
    platform = trial_platform(surface[0], Layout(2, 2))
    assert platform.params.cloth_carry_gain == 0.2  # type: ignore[attr-defined]
    assert EXPERIMENT.command(ExperimentOptions(quick=True, surface_config=path)) == (
        f"mantagrid surface validate --quick --surface-config {path}"
    )


def test_a_trial_can_run_without_its_backends_tuning() -> None:
    """The surface's validation runs both backends under the sheet's (the fabric's) tuning."""
    from mantagrid.experiments.trials import BACKEND_TUNING, trial_reach_config, tuning_digest
    from mantagrid.runtime.tuning import tuned_reach_config

    (surface,) = on_backend(TRIALS, "surface", tuned=True)
    plain = Trial(surface.key, {**surface.params, BACKEND_TUNING: False}, surface.seed)
    assert trial_reach_config(surface) == tuned_reach_config("draped", backend="surface")
    assert trial_reach_config(plain) == tuned_reach_config("draped")
    assert tuning_digest(surface.params) != tuning_digest(plain.params)


def test_sheet_tuning_only_runs_the_surface_under_the_fabrics_controller() -> None:
    """``--sheet-tuning``: the surface's rows under the sheet's tuning alone, with a
    definition of their own (rows of the two never stand in for each other)."""
    from mantagrid.experiments.trials import trial_reach_config
    from mantagrid.runtime.tuning import tuned_reach_config

    (own,) = on_backend(TRIALS, "surface", tuned=True)
    (plain,) = on_backend(TRIALS, "surface", tuned=True, backend_tuning=False)
    assert own.key == plain.key and own.definition != plain.definition
    assert trial_reach_config(plain) == tuned_reach_config("draped")
    options = ExperimentOptions(backend="surface", backend_tuning=False)
    assert experiment_command("reach-suite", options).endswith("--backend surface --sheet-tuning")
    assert "--sheet-tuning" not in experiment_command("reach-suite", ExperimentOptions())

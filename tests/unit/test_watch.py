"""Watching episodes from outside a job (``runtime.watch``) and running one experiment trial
by its key (``experiments.single``), on the MuJoCo-free mock backend and stand-in trials."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from mantagrid.errors import ExperimentError
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext
from mantagrid.experiments.runner import row_path, run_trials
from mantagrid.experiments.single import run_single_trial, select_trial, trial_keys
from mantagrid.experiments.trials import Trial
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Platform, Scene
from mantagrid.platform.mock import MockPlatform
from mantagrid.recording import MemoryRecorder
from mantagrid.runtime.loop import run_episode
from mantagrid.runtime.programs import GeneratorProgram, ProgramGenerator, request
from mantagrid.runtime.watch import watchers, watching

LAYOUT = Layout(1, 1)


def _hold(steps: int) -> GeneratorProgram:
    def program() -> ProgramGenerator:
        for _ in range(steps + 1):
            yield request("holder", "hold", {})
        return "held"

    return GeneratorProgram("holder", program())


def _episode(platform: MockPlatform, steps: int = 3) -> None:
    obs = platform.reset(Scene((PlacedObject(get_object("sphere"), 0.0, 0.0),)))
    run_episode(platform, [_hold(steps)], obs, max_steps=10)


def test_a_watcher_sees_every_period_of_the_episodes_in_its_block_only() -> None:
    seen: list[Platform] = []
    memory = MemoryRecorder()

    def factory(platform: Platform) -> MemoryRecorder:
        seen.append(platform)
        return memory

    platform = MockPlatform(LAYOUT)
    with watching(factory):
        _episode(platform, steps=3)
    assert seen == [platform]
    assert [round(o.time_s, 3) for o in memory.observations] == [0.1, 0.2, 0.3]
    _episode(platform, steps=3)  # after the block: not watched
    assert len(memory.observations) == 3 and watchers(platform) == []


def test_a_factory_may_decline_and_blocks_nest() -> None:
    outer, inner = MemoryRecorder(), MemoryRecorder()
    platform = MockPlatform(LAYOUT)
    with watching(lambda _p: outer):
        with watching(lambda _p: None):
            _episode(platform)
        assert outer.observations == []
        with watching(lambda _p: inner):
            _episode(platform)
        _episode(platform)
    assert len(inner.observations) == 3 and len(outer.observations) == 3


class _Counting:
    """A stand-in experiment whose trial rows count how often each trial ran."""

    name = "counting"

    def __init__(self) -> None:
        self.runs: dict[str, int] = {}

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        n = 2 if options.quick else 12
        return [Trial(f"t{i}", {"i": i}, seed=i) for i in range(n)]

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        self.runs[trial.key] = self.runs.get(trial.key, 0) + 1
        return {"value": trial.params["i"] * 10, "run": self.runs[trial.key]}

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        return ExperimentReport(self.name, "")

    def command(self, options: ExperimentOptions) -> str:
        return "mantagrid experiment counting"


def _options(tmp_path: Path, quick: bool = False) -> ExperimentOptions:
    return ExperimentOptions(quick=quick, out_dir=tmp_path, show_progress=False)


def test_one_trial_runs_again_though_stored_and_replaces_its_row(tmp_path: Path) -> None:
    experiment = _Counting()
    options = _options(tmp_path)
    run_trials(experiment.trials(options), experiment.run_trial, tmp_path, show_progress=False)
    assert experiment.runs["t3"] == 1
    row = run_single_trial(experiment, options, "t3")
    assert row["value"] == 30 and row["run"] == 2 and experiment.runs["t4"] == 1
    assert json.loads(row_path(tmp_path, "t3").read_text())["run"] == 2


def test_an_unknown_trial_names_some_keys_and_how_to_list_them(tmp_path: Path) -> None:
    experiment = _Counting()
    with pytest.raises(ExperimentError) as error:
        select_trial(experiment, _options(tmp_path), "t99")
    text = str(error.value)
    assert "no trial 't99'" in text and "t0, t1" in text and "and 4 more" in text
    assert "--list-trials" in text
    assert trial_keys(experiment, _options(tmp_path, quick=True)) == ["t0", "t1"]
    assert experiment.runs == {}

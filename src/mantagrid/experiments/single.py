"""One trial of an experiment, chosen by its key: ``mantagrid experiment NAME --trial KEY``.

To look at one trial closely (``--view`` shows it in the browser) it is run again in this
process, whatever is stored, and its row replaces the stored one (a trial is a pure function
of its parameters and seed, so the row is the same on the same machine and versions).
``--list-trials`` prints the keys of the trials the options select.
"""

from __future__ import annotations

from typing import Any

from mantagrid.errors import ExperimentError
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import Experiment
from mantagrid.experiments.rows import run_and_store
from mantagrid.experiments.trials import Trial

_SHOWN_KEYS = 8
"""How many trial keys an unknown ``--trial`` error lists."""


def trial_keys(experiment: Experiment, options: ExperimentOptions) -> list[str]:
    """The keys of the trials ``options`` select, in run order."""
    return [trial.key for trial in experiment.trials(options)]


def select_trial(experiment: Experiment, options: ExperimentOptions, key: str) -> Trial:
    """The trial called ``key`` among those ``options`` select."""
    trials = experiment.trials(options)
    for trial in trials:
        if trial.key == key:
            return trial
    shown = ", ".join(t.key for t in trials[:_SHOWN_KEYS])
    more = f" and {len(trials) - _SHOWN_KEYS} more" if len(trials) > _SHOWN_KEYS else ""
    raise ExperimentError(
        f"{experiment.name} has no trial {key!r} with these options; trials: {shown}{more} "
        "(--list-trials lists them all)"
    )


def run_single_trial(
    experiment: Experiment, options: ExperimentOptions, key: str
) -> dict[str, Any]:
    """Run the trial ``key`` here (again, if it was stored) and store its row."""
    trial = select_trial(experiment, options, key)
    options.out_dir.mkdir(parents=True, exist_ok=True)
    return run_and_store(experiment.run_trial, trial, options.out_dir)

"""Trials: the independent runs an experiment is made of."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mantagrid.experiments.options import DEFAULT_BACKEND


@dataclass(frozen=True)
class Trial:
    """One independent run of an experiment."""

    key: str
    """Unique within the experiment; names the row file and the run folder."""
    params: Mapping[str, Any]
    seed: int = 0
    definition: str = ""
    """A fingerprint of what the params name (e.g. a hash of the scenario they select): a
    stored row made under another definition is stale and the trial runs again."""


def on_backend(trials: list[Trial], backend: str) -> list[Trial]:
    """The trials to run on ``backend``: on the default (fabric) backend they are unchanged;
    on another the key gets the backend's name in front and the params a ``backend``."""
    if backend in (DEFAULT_BACKEND, "sim"):  # "sim": rows made before the rename
        return trials
    return [
        Trial(f"{backend}-{t.key}", {**t.params, "backend": backend}, t.seed, t.definition)
        for t in trials
    ]


def trial_backend(trial: Trial) -> str:
    return str(trial.params.get("backend", DEFAULT_BACKEND))

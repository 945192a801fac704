"""What a user can ask of an experiment run (the ``mantagrid experiment`` options)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from mantagrid.configuration import ConfigModel
from mantagrid.experiments.executor_spec import ExecutorSpec
from mantagrid.layout import parse_grid

DEFAULT_BACKEND: Literal["fabric"] = "fabric"
DEFAULT_FABRIC: Literal["draped"] = "draped"
"""The sheet experiments run on unless asked (platform.fabric.config.DEFAULT_SHEET)."""
BACKENDS = ("fabric", "sim", "surface")
"""The backends experiments run on (``sim`` is the fabric's old name)."""


class ExperimentOptions(ConfigModel):
    """Options of one experiment run; every experiment reads the ones that concern it."""

    quick: bool = Field(False, description="a small subset that runs in minutes")
    grid: str | None = Field(None, description="only this grid (ROWSxCOLS)")
    out_dir: Path = Field(Path("runs/experiments"), description="tables, figures, rows, runs")
    jobs: int = Field(
        1, ge=1, le=256, description="trials run in parallel (processes, or Ray tasks in flight)"
    )
    executor: Literal["local", "ray"] = Field(
        "local", description="where trials run: this machine's processes, or Ray tasks"
    )
    address: str | None = Field(
        None, description="--executor ray: local (default), auto, HOST:PORT or ray://HOST:PORT"
    )
    show_progress: bool = True
    mode: Literal["timed", "closed-loop"] | None = Field(None, description="only this mode")
    backend: Literal["fabric", "surface"] = DEFAULT_BACKEND
    fabric: Literal["draped", "taut"] = Field(
        DEFAULT_FABRIC, description="the fabric backend's sheet: the paper's draped one or taut"
    )
    repeats: int | None = Field(
        None, ge=1, le=100, description="at most this many repeats (seeds) of each trial"
    )
    fabric_config: Path | None = Field(
        None, description="a whole fabric config (YAML; e.g. a calibration) instead of --fabric"
    )
    backend_tuning: bool = Field(
        True,
        description="run the backend's own control tuning over the sheet's (the surface's, "
        "runtime.tuning.BACKEND_TUNINGS); False (--sheet-tuning): the sheet's alone",
    )
    draw_seed: int | None = Field(
        None,
        ge=0,
        description="the reach suite: draw its tasks from this seed instead of its fixed one "
        "(a held-out draw to check a tuning on)",
    )
    surface_config: Path | None = Field(
        None,
        description="surface validation only: a surface parameter file (YAML) for the surface "
        "side instead of the parameters shipped for the sheet",
    )
    extra: dict[str, Any] = Field(default_factory=dict)

    @field_validator("backend", mode="before")
    @classmethod
    def _old_name(cls, value: Any) -> Any:
        return "fabric" if value == "sim" else value

    @model_validator(mode="after")
    def _executor(self) -> ExperimentOptions:
        self.executor_spec()  # a ConfigError (one line) for an address without Ray, a bad one
        return self

    def executor_spec(self) -> ExecutorSpec:
        """The executor these options name (:mod:`mantagrid.experiments.executors`)."""
        return ExecutorSpec(self.executor, self.address)

    @field_validator("grid")
    @classmethod
    def _grid(cls, value: str | None) -> str | None:
        if value is not None:
            parse_grid(value)
        return value

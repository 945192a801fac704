"""One interference trial: a scenario with one strategy, through the episode loop."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.control.arbiter import ActuatorRequest
from mantagrid.control.compensation import Compensation
from mantagrid.events import Event
from mantagrid.experiments.interference.metrics import passive_summary
from mantagrid.experiments.interference.programs import (
    covered_modules,
    jittered,
    reach_program,
    slope_program,
    still_program,
)
from mantagrid.experiments.interference.scenarios import (
    ACTIVE_OBJECT,
    NAME,
    SCENARIOS,
    SETTLE_S,
    STRATEGY_CHOICES,
    Scenario,
    StrategyChoice,
)
from mantagrid.experiments.trials import Trial, trial_platform
from mantagrid.layout import Layout
from mantagrid.objects import ObjectSpec, resolve_object, with_name
from mantagrid.platform.base import Observation, PlacedObject, Platform, Scene
from mantagrid.recording import RunFolder, RunRecorder
from mantagrid.recording.recorder import StepRecord
from mantagrid.runtime.loop import run_episode
from mantagrid.runtime.programs import GeneratorProgram, Program


@dataclass
class ScenarioCompensation:
    """The strategy on the scenario's modules (a loop compensator): the modules a running
    program commanded in full last are active; ``protect`` (the passive objects' modules,
    as the paper does) or, with None, every neighbour the strategy reaches is passive."""

    strategy: Compensation
    layout: Layout
    active: dict[str, set[int]]
    """Each program's active modules (kept while it requests fewer actuators)."""
    protect: tuple[int, ...] | None
    occupied: tuple[int, ...]
    stroke_m: tuple[float, float]

    def writes(
        self,
        requests: Mapping[str, ActuatorRequest],
        heights: Mapping[int, float],
        observation: Observation,
    ) -> list[ActuatorRequest]:
        active: set[int] = set()
        for name, request in requests.items():
            self.active[name] = covered_modules(self.layout, request.heights) or self.active[name]
            active |= self.active[name]
        extra = self.strategy.compensate(
            self.layout,
            active,
            heights,
            # an active object pushed into a protected module makes it active
            passive=None if self.protect is None else [m for m in self.protect if m not in active],
            stroke_m=self.stroke_m,
            occupied=self.occupied,
        )
        if not extra:
            return []
        return [ActuatorRequest("compensation", "compensation", 0, extra, "compensation")]


@dataclass
class TruthProbe:
    """A loop recorder of the passive objects' true positions after every step."""

    platform: Platform
    names: Sequence[str]
    times: list[float] = field(default_factory=list)
    tracks: list[list[tuple[float, float]]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.tracks = [[] for _ in self.names]

    def sample(self, observation: Observation) -> None:
        truth = self.platform.true_positions()
        self.times.append(observation.time_s)
        for k, name in enumerate(self.names):
            self.tracks[k].append((float(truth[name][0]), float(truth[name][1])))

    def record_step(self, step: StepRecord) -> None:
        self.sample(step.observation)

    def record_event(self, event: Event, source: str | None) -> None:
        return None


def _programs(
    platform: Platform,
    scenario: Scenario,
    actives: Sequence[ObjectSpec],
    starts: Sequence[Any],
    seed: int,
) -> list[Program]:
    layout = platform.layout
    period = platform.control_period_s
    stroke = (platform.limits.lower_m, platform.limits.upper_m)
    out: list[Program] = []
    for spec, task, start in zip(actives, scenario.active, starts, strict=False):
        if task.kind == "slope":
            gen = slope_program(layout, task, task.schedule(), period, name=spec.name)
            out.append(GeneratorProgram(spec.name, gen))
        elif task.kind == "still":
            out.append(
                GeneratorProgram(
                    spec.name, still_program(layout, task.module, period, name=spec.name)
                )
            )
        else:
            out.append(reach_program(layout, task, spec, start, seed, stroke, scenario.max_sim_s))
    return out


def _run_config(
    scenario: Scenario, choice: StrategyChoice, strategy: Compensation, passive: ObjectSpec
) -> dict[str, Any]:
    protect = choice.protect == "object"
    return {
        "experiment": NAME,
        "scenario": scenario.key,
        "grid": scenario.grid,
        "active": [
            {
                "kind": t.kind,
                "module": t.module,
                "offset": list(t.offset),
                "dst": t.dst,
                **({"waypoints": [list(w) for w in t.waypoints]} if t.waypoints else {}),
            }
            for t in scenario.active
        ],
        "active_object": resolve_object(ACTIVE_OBJECT).to_dict(),
        "passive_object": passive.to_dict(),
        "passive_modules": list(scenario.passive_modules),
        "compensation": {
            "label": choice.label,
            **strategy.describe(),
            "protect": "passive object modules" if protect else "every neighbour of an active",
        },
        "max_sim_s": scenario.max_sim_s,
    }


def run_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    """Simulate one scenario with one strategy; return the passive objects' metrics."""
    scenario = SCENARIOS[trial.params["scenario"]]
    choice = STRATEGY_CHOICES[trial.params["strategy"]]
    strategy = choice.build()
    layout = Layout.from_grid(scenario.grid)
    passive_spec = resolve_object(trial.params["object"])
    active_spec = resolve_object(ACTIVE_OBJECT)
    actives = [with_name(active_spec, f"active-M{t.module}") for t in scenario.active]
    passives = [with_name(passive_spec, f"passive-M{m}") for m in scenario.passive_modules]
    rng = np.random.default_rng(trial.seed)
    starts = [
        jittered(layout.module_center(m), rng)
        for m in (*(t.module for t in scenario.active), *scenario.passive_modules)
    ]
    placed = [PlacedObject(s, *xy) for s, xy in zip([*actives, *passives], starts, strict=True)]
    run_config = _run_config(scenario, choice, strategy, passive_spec)
    platform = trial_platform(trial, layout)
    with (
        RunFolder(
            root=runs_dir, name=f"{NAME}-{trial.key}", config=run_config, seed=trial.seed
        ) as folder,
        platform,
    ):
        programs = _programs(platform, scenario, actives, starts, trial.seed)
        obs = platform.reset(Scene(tuple(placed), seed=trial.seed))
        level = platform.level()
        for _ in range(int(round(SETTLE_S / platform.control_period_s))):
            obs = platform.apply(level)  # objects come to rest before p(0) is taken
        probe = TruthProbe(platform, [p.name for p in passives])
        probe.sample(obs)
        compensator = ScenarioCompensation(
            strategy,
            layout,
            {p.name: {t.module} for p, t in zip(programs, scenario.active, strict=True)},
            scenario.passive_modules if choice.protect == "object" else None,
            scenario.passive_modules,
            (platform.limits.lower_m, platform.limits.upper_m),
        )
        episode = run_episode(
            platform,
            programs,
            obs,
            max_steps=int(round(scenario.max_sim_s / platform.control_period_s)),
            recorders=[RunRecorder(folder), probe],
            compensator=compensator,
        )
        outcomes = [str(episode.results.get(p.name, "cut")) for p in programs]
        summary = passive_summary(layout, scenario, passives, probe.tracks)
        folder.write_summary({"active_outcomes": outcomes, "passive": summary})
    first = summary[0]
    return {
        **trial.params,
        "grid": scenario.grid,
        "strategy_config": run_config["compensation"],
        "active_outcomes": outcomes,
        "duration_s": probe.times[-1] - probe.times[0],
        **{k: first[k] for k in ("rmse", "d_max", "d_final", "lost", "off_platform")},
        "passive": summary,
        "run_dir": str(folder.path),
    }

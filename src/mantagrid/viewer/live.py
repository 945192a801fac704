"""The live viewer: a :class:`~mantagrid.recording.recorder.Recorder` in the episode loop
that draws every control period in the browser and paces the run.

Upkie/Gymnasium style: the caller makes the platform and the viser server and passes them
in; nothing is created at import. After each period the viewer turns the step into a frame
(``viewer/live_frames.py``), updates the scene (``viewer/scene.py``), sleeps to hold the asked
speed (``viewer/pacing.py``) and, while paused, blocks the loop until *step* or *resume*.

The page's requests (a target for an object, a compensation strategy, an object to add)
are queued for whoever runs the episodes (``viewer/session.py``, ``mantagrid view``); a
viewer made with ``interactive=False`` (``--view`` on ``demo``, ``reach``, ``run``) shows and
paces only.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Mapping, Sequence

import viser

from mantagrid.control.compensation import STRATEGIES
from mantagrid.errors import ConfigError, PointOutsideError
from mantagrid.events import Event
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import Observation, Platform
from mantagrid.recording.recorder import StepRecord
from mantagrid.viewer.controls import LiveControls
from mantagrid.viewer.live_frames import (
    SheetSource,
    frame_from_observation,
    frame_from_step,
    scene_setup,
)
from mantagrid.viewer.pacing import Pacer
from mantagrid.viewer.page_commands import (
    AddCommand,
    CompensationCommand,
    TargetCommand,
    ViewerCommand,
)
from mantagrid.viewer.scene import ViewerScene

_WAIT_S = 0.05
"""How often a paused loop looks again whether it may go on (or was closed)."""


class LiveViewer:
    """Shows a run on ``platform`` with ``objects`` on ``server`` as it goes."""

    def __init__(
        self,
        server: viser.ViserServer,
        platform: Platform,
        objects: Sequence[ObjectSpec],
        *,
        targets: Mapping[str, tuple[float, float]] | None = None,
        routes: Mapping[str, tuple[int, ...]] | None = None,
        speed: float | None = 1.0,
        interactive: bool = False,
        pacer: Pacer | None = None,
    ) -> None:
        self.server = server
        self.platform = platform
        self.layout = platform.layout
        self.rest_height_m = platform.limits.rest_height_m
        self.sheet = SheetSource(platform)
        setup = scene_setup(platform, objects, self.sheet, targets=targets, routes=routes)
        self.scene = ViewerScene(server, setup)
        self.pacer = pacer or Pacer(speed)
        self.steps = 0
        """Control periods shown."""
        self.commands: queue.SimpleQueue[ViewerCommand] = queue.SimpleQueue()
        self._state = threading.Condition()
        self._paused = False
        self._step_tokens = 0
        self._closed = False
        self._drawing = threading.Lock()
        """Held while the scene is drawn, so :meth:`close` never removes it mid-frame."""
        self._events: list[Event] = []
        self.on_compensation: Callable[[str], None] | None = None
        """Called (from the page's thread) when the page picks a strategy, if set."""
        self.controls = LiveControls(server, self, interactive)

    # ------------------------------------------------------------------ the page's requests
    @property
    def object_names(self) -> list[str]:
        return [spec.name for spec in self.scene.setup.objects]

    @property
    def paused(self) -> bool:
        return self._paused

    def pause(self) -> None:
        with self._state:
            self._paused = True
            self._step_tokens = 0

    def resume(self) -> None:
        with self._state:
            self._paused = False
            self._state.notify_all()
        self.pacer.restart()

    def step_once(self) -> None:
        """While paused: let the loop run one more control period."""
        with self._state:
            if self._paused:
                self._step_tokens += 1
                self._state.notify_all()

    def set_speed(self, speed: float | None) -> None:
        self.pacer.set_speed(speed)

    def send_target(self, name: str, target: tuple[float, float]) -> None:
        """Ask the executor to send object ``name`` to ``target`` (x, y)."""
        if name not in self.object_names:
            raise ConfigError(f"no object {name!r} in the scene; objects: {self.object_names}")
        if not self.layout.contains(*target):
            raise PointOutsideError(f"target ({target[0]:g}, {target[1]:g}) is off the grid")
        self.commands.put(TargetCommand(name, (float(target[0]), float(target[1]))))
        self.controls.show(
            self.pacer.describe(), f"{name}: target ({target[0]:+.2f}, {target[1]:+.2f}) sent"
        )

    def set_compensation(self, strategy: str) -> None:
        if strategy not in STRATEGIES:
            raise ConfigError(f"unknown compensation strategy {strategy!r}")
        if self.on_compensation is not None:
            self.on_compensation(strategy)
        else:
            self.commands.put(CompensationCommand(strategy))

    def add_object(self, spec: ObjectSpec) -> None:
        self.commands.put(AddCommand(spec))

    def take_commands(self) -> list[ViewerCommand]:
        """The page's requests so far (each once)."""
        out: list[ViewerCommand] = []
        while True:
            try:
                out.append(self.commands.get_nowait())
            except queue.Empty:
                return out

    # ------------------------------------------------------------------ the loop's side
    def show(self, observation: Observation) -> None:
        """Draw ``observation`` (after a reset, before the first period)."""
        self.scene.update(frame_from_observation(observation, self.sheet))

    def reset(self, objects: Sequence[ObjectSpec], observation: Observation) -> None:
        """The platform was reset with ``objects``: rebuild the scene and show the start."""
        old = self.scene.setup
        self.sheet = SheetSource(self.platform)
        setup = scene_setup(
            self.platform, objects, self.sheet, targets=old.targets, routes=old.routes
        )
        self.scene.rebuild(setup)
        self.controls.objects_changed([s.name for s in objects])
        self.pacer.restart()
        self.show(observation)

    def note(self, event: Event) -> None:
        """An event of the viewer's own (a target sent, an object added) for the timeline."""
        self._events.append(event)

    def record_event(self, event: Event, source: str | None) -> None:
        self._events.append(event)

    def record_step(self, step: StepRecord) -> None:
        events, self._events = self._events, []
        with self._drawing:
            if self._closed:
                return
            self.scene.update(frame_from_step(step, self.sheet, events))
        self.steps += 1
        self.pacer.tick(step.observation.time_s)
        with self._drawing:
            if not self._closed:
                self.controls.show(self.pacer.describe())
        self._gate()

    def _gate(self) -> None:
        """Block while paused, until a step token, a resume or close."""
        with self._state:
            while self._paused and not self._closed:
                if self._step_tokens > 0:
                    self._step_tokens -= 1
                    break
                self._state.wait(_WAIT_S)
        if self._paused:
            self.pacer.restart()

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """Release a paused loop and take the viewer off the page (the server stays)."""
        with self._state:
            self._closed = True
            self._state.notify_all()
        with self._drawing:
            self.controls.remove()
            self.scene.remove()

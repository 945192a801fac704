"""One experiment trial in the browser: ``mantagrid experiment NAME --trial KEY --view``.

A trial builds its own platforms and runs its own episodes (``experiments/``), so it is
watched from outside (:func:`mantagrid.runtime.watch.watching`): :class:`TrialViewer` is the
factory that gives each episode a :class:`~mantagrid.viewer.live.LiveViewer` of its
platform — the same one for every episode on one platform and scene, a new one (on the same
server and page) when the trial moves to a new platform or resets it with other objects.
The routes come from the programs' ``route`` events; a trial's targets are its own business
and are not shown.
"""

from __future__ import annotations

import viser

from mantagrid.events import Event
from mantagrid.objects import ObjectSpec
from mantagrid.platform.base import Platform
from mantagrid.recording.recorder import StepRecord
from mantagrid.viewer.live import LiveViewer


class _Watched:
    """The recorder an episode gets: the live viewer, plus the routes its events name."""

    def __init__(self, viewer: LiveViewer) -> None:
        self.viewer = viewer
        self.routes: dict[str, tuple[int, ...]] = {}

    def record_step(self, step: StepRecord) -> None:
        self.viewer.record_step(step)

    def record_event(self, event: Event, source: str | None) -> None:
        modules = event.data.get("modules")
        if event.kind == "route" and isinstance(modules, list | tuple):
            self.routes[source or "route"] = tuple(int(m) for m in modules)
            self.viewer.scene.set_routes(self.routes)
        self.viewer.record_event(event, source)


class TrialViewer:
    """A :data:`~mantagrid.runtime.watch.WatchFactory` that shows every episode on ``server``."""

    def __init__(self, server: viser.ViserServer, *, speed: float | None = 1.0) -> None:
        self.server = server
        self.speed = speed
        self.episodes = 0
        """Episodes shown."""
        self._platform: Platform | None = None
        self._objects: tuple[ObjectSpec, ...] = ()
        self._watched: _Watched | None = None

    def __call__(self, platform: Platform) -> _Watched:
        scene = platform.scene
        objects = tuple(placed.spec for placed in scene.objects) if scene is not None else ()
        self.episodes += 1
        if self._watched is None or platform is not self._platform or objects != self._objects:
            self.close()
            viewer = LiveViewer(self.server, platform, objects, speed=self.speed)
            self._watched = _Watched(viewer)
            self._platform, self._objects = platform, objects
        return self._watched

    @property
    def viewer(self) -> LiveViewer | None:
        """The viewer of the platform shown last."""
        return None if self._watched is None else self._watched.viewer

    def close(self) -> None:
        """Take the last viewer off the page (the server stays)."""
        if self._watched is not None:
            self._watched.viewer.close()
            self._watched = None

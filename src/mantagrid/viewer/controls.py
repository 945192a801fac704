"""The page's controls of a live run (viser GUI): pause, step, speed, the achieved
real-time factor; and, in an interactive run (``mantagrid view``), the object to send, a
click on the sheet for its target, the compensation strategy and an object to add.

Each callback only calls the :class:`~mantagrid.viewer.live.LiveViewer` (which locks or
queues); nothing here touches the simulation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import viser

from mantagrid.control.compensation import STRATEGIES
from mantagrid.objects import CATALOGUE
from mantagrid.viewer.pacing import SPEEDS
from mantagrid.viewer.page_commands import ray_to_plane

if TYPE_CHECKING:
    from mantagrid.viewer.live import LiveViewer


def speed_label(speed: float | None) -> str:
    """The dropdown's label of ``speed`` (the nearest choice)."""
    for label, value in SPEEDS.items():
        if value == speed:
            return label
    return "×1"


class LiveControls:
    """The widgets of one live viewer on its server."""

    def __init__(self, server: viser.ViserServer, viewer: LiveViewer, interactive: bool) -> None:
        self.server = server
        self.viewer = viewer
        gui = server.gui
        self.pause = gui.add_checkbox("pause", viewer.paused, order=1.0)
        self.step = gui.add_button("step one period", order=2.0, hint="while paused")
        self.speed = gui.add_dropdown(
            "speed", tuple(SPEEDS), initial_value=speed_label(viewer.pacer.speed), order=3.0
        )
        self.rate = gui.add_markdown("real-time factor –", order=4.0)
        self.pause.on_update(self._on_pause)
        self.step.on_click(lambda _: viewer.step_once())
        self.speed.on_update(lambda _: viewer.set_speed(SPEEDS[self.speed.value]))
        self.status = gui.add_markdown("", order=5.0)
        self.interactive = interactive
        if interactive:
            self._build_interactive(viewer.object_names)
        else:
            self.status.content = (
                "targets, compensation and new objects: in `mantagrid view`; this run follows "
                "its task"
            )

    def _build_interactive(self, names: Sequence[str]) -> None:
        gui = self.server.gui
        self.obj = gui.add_dropdown(
            "object",
            tuple(names) or ("none",),
            initial_value=names[0] if names else "none",
            order=10.0,
        )
        self.hint = gui.add_markdown("click on the sheet: the object's target", order=11.0)
        self.compensation = gui.add_dropdown(
            "compensation", tuple(STRATEGIES), initial_value="level", order=12.0
        )
        self.catalogue = gui.add_dropdown(
            "catalogue", tuple(CATALOGUE), initial_value="cube", order=13.0
        )
        self.add = gui.add_button("add object", order=14.0)
        self.compensation.on_update(
            lambda _: self.viewer.set_compensation(str(self.compensation.value))
        )
        self.add.on_click(lambda _: self.viewer.add_object(CATALOGUE[str(self.catalogue.value)]))
        self.server.scene.on_click()(self._on_scene_click)

    def _on_pause(self, _: Any) -> None:
        if self.pause.value:
            self.viewer.pause()
        else:
            self.viewer.resume()

    def _on_scene_click(self, event: Any) -> None:
        """A click in the 3D view: the selected object's target where the ray meets the
        sheet's rest plane, if that is on the grid."""
        viewer = self.viewer
        point = ray_to_plane(event.ray_origin, event.ray_direction, viewer.rest_height_m)
        name = str(self.obj.value)
        if point is None or name not in viewer.object_names:
            return
        if not viewer.layout.contains(*point):
            self.status.content = f"({point[0]:+.2f}, {point[1]:+.2f}) is off the grid"
            return
        viewer.send_target(name, point)

    def objects_changed(self, names: Sequence[str]) -> None:
        """The scene was rebuilt with these objects."""
        if self.interactive and names:
            self.obj.options = tuple(names)

    def show(self, rate: str, status: str | None = None) -> None:
        self.rate.content = rate
        if status is not None:
            self.status.content = status

    def remove(self) -> None:
        for handle in (self.pause, self.step, self.speed, self.rate, self.status):
            handle.remove()
        if self.interactive:
            for extra in (self.obj, self.hint, self.compensation, self.catalogue, self.add):
                extra.remove()

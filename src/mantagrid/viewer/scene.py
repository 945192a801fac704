"""The 3D scene of the browser viewer (viser): a :class:`SceneSetup` drawn once, then
:class:`ViewerFrame` after frame.

What it draws: the sheet (its triangles with each frame's vertices), the actuators as posts
up to their measured height with a marker at the commanded height, the objects with their
true shapes and sizes, the module boundaries and numbers, the targets and planned module
paths, a bounded trail per object, and the events as a list of marks with their times (a
panel in the page). The live viewer (``viewer/live.py``) and the replay feed it the same
frames; the page's controls are theirs, not the scene's.

Needs the ``view`` extra (viser); the caller makes the server (``viewer.server``).
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import viser

from mantagrid.events import Event
from mantagrid.objects import ObjectSpec
from mantagrid.viewer.frames import FloatArray, ObjectPose, SceneSetup, ViewerFrame

TRAIL_POINTS = 400
"""Positions kept per object trail (40 s at the control rate)."""
EVENTS_SHOWN = 12
"""The latest events listed in the page."""
POST_RADIUS_M = 0.012
SHEET_COLOUR = (120, 170, 220)
POST_COLOUR = (110, 110, 120)
COMMAND_COLOUR = (240, 140, 30)
BOUNDARY_COLOUR = (40, 40, 40)
TARGET_COLOUR = (220, 30, 60)
ROUTE_COLOUR = (60, 160, 60)
OBJECT_COLOURS = (
    (230, 80, 50),
    (240, 190, 50),
    (80, 170, 80),
    (150, 90, 200),
    (40, 150, 210),
    (230, 120, 180),
    (140, 100, 60),
)
_LYING = (math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0)
"""A lying cylinder's axis along the body's x (as the MuJoCo builders turn it)."""


def object_colour(index: int) -> tuple[int, int, int]:
    """The colour of the ``index``-th object (the same in its trail)."""
    return OBJECT_COLOURS[index % len(OBJECT_COLOURS)]


def event_mark(event: Event) -> str:
    """One line of the events panel: time, kind, message."""
    return f"t={event.time_s:7.2f} s · **{event.kind}** · {event.message}"


class ViewerScene:
    """The scene of one run on a viser server: build with a setup, then :meth:`update`.

    The handles are public for tests and for the pages built on it: :attr:`sheet`,
    :attr:`posts`, :attr:`command_marks`, :attr:`objects`, :attr:`labels`,
    :attr:`target_marks`, :attr:`route_lines`, :attr:`trail_lines`.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        setup: SceneSetup,
        *,
        trail_points: int = TRAIL_POINTS,
        root: str = "/mantagrid",
    ) -> None:
        self.server = server
        self.root = root
        self.trail_points = trail_points
        self.sheet: viser.MeshHandle | None = None
        self.posts: list[viser.CylinderHandle] = []
        self.command_marks: list[viser.CylinderHandle] = []
        self.objects: dict[str, viser.FrameHandle] = {}
        self.labels: dict[str, viser.LabelHandle] = {}
        self.target_marks: dict[str, viser.CylinderHandle] = {}
        self.route_lines: dict[str, viser.LineSegmentsHandle] = {}
        self.trail_lines: dict[str, viser.LineSegmentsHandle] = {}
        self.trails: dict[str, deque[FloatArray]] = {}
        self.events: list[Event] = []
        self.frame: ViewerFrame | None = None
        self.info = server.gui.add_markdown("", order=1000.0)
        self.timeline = server.gui.add_markdown("**Events**: none yet", order=1001.0)
        self.setup = setup
        self._build()

    # ------------------------------------------------------------------ building
    def _name(self, *parts: str) -> str:
        return "/".join((self.root, *parts))

    def _build(self) -> None:
        setup = self.setup
        self._set_camera()
        with self.server.atomic():
            self._build_grid()
            self._build_posts()
            for index, spec in enumerate(setup.objects):
                self._add_object(index, spec)
            self.set_targets(setup.targets)
            self.set_routes(setup.routes)
        self.info.content = self._info_text()

    def _set_camera(self) -> None:
        """A new page looks at the grid from the front (-y) and above, all of it in view."""
        layout = self.setup.layout
        size = max(layout.width_m, layout.height_m)
        z = self.setup.rest_height_m
        camera = self.server.initial_camera
        right = 0.2 * size  # the grid left of the page's panel
        camera.look_at = (right, -0.05 * size, z)
        camera.position = (right, -0.9 * size, z + 0.85 * size)
        camera.up = (0.0, 0.0, 1.0)

    def _build_grid(self) -> None:
        """Module boundaries (lines just above the rest height) and module numbers."""
        layout = self.setup.layout
        z = self.setup.rest_height_m + 0.005
        x0, x1 = layout.x_min, layout.x_min + layout.width_m
        y1, y0 = layout.y_max, layout.y_max - layout.height_m
        segments = [[[x, y0, z], [x, y1, z]] for x in np.linspace(x0, x1, layout.cols + 1)] + [
            [[x0, y, z], [x1, y, z]] for y in np.linspace(y0, y1, layout.rows + 1)
        ]
        self.boundaries = self.server.scene.add_line_segments(
            self._name("boundaries"),
            np.asarray(segments, dtype=np.float32),
            BOUNDARY_COLOUR,
            thickness=2.0,
            thickness_units="screen",
        )
        for module in range(layout.n_modules):
            cx, cy = layout.module_center(module)
            self.labels[f"M{module}"] = self.server.scene.add_label(
                self._name("labels", f"M{module}"),
                f"M{module}",
                position=(cx, cy, z + 0.15),
                anchor="center-center",
            )

    def _build_posts(self) -> None:
        tops = self.setup.actuator_tops(np.zeros(self.setup.layout.n_actuators))
        for index, (x, y, z) in enumerate(tops):
            self.posts.append(
                self.server.scene.add_cylinder(
                    self._name("actuators", f"A{index}", "post"),
                    radius=POST_RADIUS_M,
                    height=float(z),
                    color=POST_COLOUR,
                    position=(float(x), float(y), float(z) / 2),
                    radial_segments=12,
                )
            )
            self.command_marks.append(
                self.server.scene.add_cylinder(
                    self._name("actuators", f"A{index}", "command"),
                    radius=2.2 * POST_RADIUS_M,
                    height=0.006,
                    color=COMMAND_COLOUR,
                    position=(float(x), float(y), float(z)),
                    radial_segments=16,
                )
            )

    def _add_object(self, index: int, spec: ObjectSpec) -> None:
        colour = object_colour(index)
        frame = self.server.scene.add_frame(
            self._name("objects", spec.name), show_axes=False, position=(0.0, 0.0, -10.0)
        )
        geom = self._name("objects", spec.name, "shape")
        if spec.shape == "sphere":
            self.server.scene.add_icosphere(geom, radius=spec.size[0], color=colour)
        elif spec.shape == "box":
            dims = 2.0 * np.asarray(spec.size, dtype=float)
            self.server.scene.add_box(geom, color=colour, dimensions=dims)
        elif spec.shape == "cylinder":
            self.server.scene.add_cylinder(
                geom,
                radius=spec.size[0],
                height=2.0 * spec.size[1],
                color=colour,
                wxyz=_LYING if spec.lying else (1.0, 0.0, 0.0, 0.0),
            )
        else:  # ellipsoid: a unit sphere scaled to the semi-axes
            self.server.scene.add_icosphere(
                geom, radius=1.0, color=colour, scale=(spec.size[0], spec.size[1], spec.size[2])
            )
        self.objects[spec.name] = frame
        self.labels[spec.name] = self.server.scene.add_label(
            self._name("objects", spec.name, "label"),
            spec.name,
            position=(0.0, 0.0, spec.half_height_m + 0.04),
            anchor="bottom-center",
        )
        self.trails[spec.name] = deque(maxlen=self.trail_points)
        self.trail_lines[spec.name] = self.server.scene.add_line_segments(
            self._name("trails", spec.name),
            np.zeros((1, 2, 3), dtype=np.float32),
            colour,
            thickness=3.0,
            thickness_units="screen",
            visible=False,
        )

    # ------------------------------------------------------------------ changing parts
    def set_targets(self, targets: Mapping[str, tuple[float, float]]) -> None:
        """Show these targets (object name to (x, y)) instead of the current ones."""
        for name in list(self.target_marks):
            if name not in targets:
                self.target_marks.pop(name).remove()
        z = self.setup.rest_height_m + 0.01
        for name, (x, y) in targets.items():
            mark = self.target_marks.get(name)
            if mark is None:
                self.target_marks[name] = self.server.scene.add_cylinder(
                    self._name("targets", name),
                    radius=0.02,
                    height=0.004,
                    color=TARGET_COLOUR,
                    position=(x, y, z),
                    opacity=0.8,
                )
            else:
                mark.position = (x, y, z)

    def set_routes(self, routes: Mapping[str, Sequence[int]]) -> None:
        """Show these planned module paths (object name to modules) instead of the current."""
        for handle in self.route_lines.values():
            handle.remove()
        self.route_lines = {}
        layout = self.setup.layout
        z = self.setup.rest_height_m + 0.02
        for name, route in routes.items():
            centres = [(*layout.module_center(m), z) for m in route]
            if len(centres) < 2:
                continue
            segments = np.array(list(itertools.pairwise(centres)), np.float32)
            self.route_lines[name] = self.server.scene.add_line_segments(
                self._name("routes", name),
                segments,
                ROUTE_COLOUR,
                thickness=5.0,
                thickness_units="screen",
            )

    def clear_trails(self) -> None:
        for name, trail in self.trails.items():
            trail.clear()
            self.trail_lines[name].visible = False

    # ------------------------------------------------------------------ frames
    def update(self, frame: ViewerFrame) -> None:
        """Move everything to ``frame``: sheet, posts, command marks, objects, trails, events."""
        self.frame = frame
        with self.server.atomic():
            self._update_sheet(frame)
            self._update_actuators(frame)
            for name, pose in frame.objects.items():
                self._update_object(name, pose)
            if frame.events:
                self.events.extend(frame.events)
                self.timeline.content = self._timeline_text()
        self.info.content = self._info_text()

    def _update_sheet(self, frame: ViewerFrame) -> None:
        if frame.sheet is None or self.setup.faces is None:
            return
        vertices = np.asarray(frame.sheet.vertices, dtype=np.float32)
        if self.sheet is None:
            self.sheet = self.server.scene.add_mesh_simple(
                self._name("sheet"),
                vertices,
                np.asarray(self.setup.faces, dtype=np.uint32),
                color=SHEET_COLOUR,
                side="double",
                opacity=0.85,
                cast_shadow=False,
            )
        else:
            self.sheet.vertices = vertices

    def _update_actuators(self, frame: ViewerFrame) -> None:
        measured = self.setup.actuator_tops(frame.measured)
        commanded = self.setup.actuator_tops(frame.commanded)
        for post, mark, top, cmd in zip(
            self.posts, self.command_marks, measured, commanded, strict=True
        ):
            height = max(float(top[2]), 0.001)
            post.height = height
            post.position = (float(top[0]), float(top[1]), height / 2)
            mark.position = (float(cmd[0]), float(cmd[1]), float(cmd[2]))

    def _update_object(self, name: str, pose: ObjectPose) -> None:
        handle = self.objects.get(name)
        if handle is None:
            return
        position = np.asarray(pose.position, dtype=float)
        handle.position = position
        handle.wxyz = np.asarray(pose.quaternion, dtype=float)
        if not pose.valid:
            return
        trail = self.trails[name]
        if trail and float(np.linalg.norm(trail[-1] - position)) < 1e-4:
            return
        trail.append(position.copy())
        if len(trail) >= 2:
            points = np.asarray(trail, dtype=np.float32)
            line = self.trail_lines[name]
            line.points = np.stack([points[:-1], points[1:]], axis=1)
            line.colors = np.broadcast_to(
                np.asarray(self._colour_of(name), dtype=np.uint8), (len(points) - 1, 2, 3)
            ).copy()
            line.visible = True

    def _colour_of(self, name: str) -> tuple[int, int, int]:
        names = [s.name for s in self.setup.objects]
        return object_colour(names.index(name)) if name in names else OBJECT_COLOURS[0]

    # ------------------------------------------------------------------ page text
    def _info_text(self) -> str:
        setup = self.setup
        frame = self.frame
        sheet = "none" if frame is None or frame.sheet is None else frame.sheet.source
        time = "–" if frame is None else f"{frame.time_s:.1f} s"
        return (
            f"**{setup.layout.grid}** grid · backend **{setup.backend}** · sheet {sheet}  \n"
            f"time {time} · {len(setup.objects)} object(s)"
        )

    def _timeline_text(self) -> str:
        shown = self.events[-EVENTS_SHOWN:][::-1]
        lines = [f"**Events** ({len(self.events)}, the latest first):", ""]
        lines += [f"- {event_mark(e)}" for e in shown]
        return "\n".join(lines)

    # ------------------------------------------------------------------ lifetime
    def rebuild(self, setup: SceneSetup) -> None:
        """Draw a new setup (an object added: the platform was reset with it)."""
        self.remove()
        self.info = self.server.gui.add_markdown("", order=1000.0)
        self.timeline = self.server.gui.add_markdown("**Events**: none yet", order=1001.0)
        self.setup = setup
        self.frame = None
        kept = self.events
        self._reset_handles()
        self.events = kept
        self._build()
        if kept:
            self.timeline.content = self._timeline_text()

    def _reset_handles(self) -> None:
        self.sheet = None
        self.posts, self.command_marks = [], []
        self.objects, self.labels, self.trails = {}, {}, {}
        self.target_marks, self.route_lines, self.trail_lines = {}, {}, {}
        self.events = []

    def remove(self) -> None:
        """Take everything of this scene off the server (the server keeps running)."""
        self.server.scene.remove_by_name(self.root)
        self.info.remove()
        self.timeline.remove()

    def summary(self) -> dict[str, Any]:
        """What the scene holds, as counts (tests, logs)."""
        return {
            "sheet": self.sheet is not None,
            "actuators": len(self.posts),
            "objects": sorted(self.objects),
            "targets": sorted(self.target_marks),
            "routes": sorted(self.route_lines),
            "events": len(self.events),
        }

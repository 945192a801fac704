"""The page of a replay: the run's 3D scene and a timeline to scrub, play and step.

The page holds the run's scene (:class:`~mantagrid.viewer.scene.ViewerScene`, the live
viewer's), a time slider over the whole run with a dot at each event, play/pause, a speed,
a step back and forward by one control period, a list of the events to jump to, the run's
status with what is missing (an interrupted run) and its outcome (``summary.json``).

Scrubbing: a frame right after the one shown is drawn as the live viewer draws it; a jump
redraws the trail of the last :data:`~mantagrid.viewer.scene.TRAIL_POINTS` frames and the
events list up to the new time, so the page always shows the run as it was at that instant.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

import numpy as np
import viser

from mantagrid.events import Event
from mantagrid.viewer.replay_frames import Replay
from mantagrid.viewer.scene import ViewerScene

SPEEDS = ("0.25x", "0.5x", "1x", "2x", "4x", "8x")
EVENT_MARKS = 24
"""The most events marked on the time slider (the first ones; the list holds them all)."""
MARK_SPACING = 0.02
"""The least distance between two slider marks, as a share of the run's length."""
LISTED_EVENTS = 200
HIDDEN_KINDS = frozenset({"arbitration"})
"""Events counted but not marked or listed (there is one per contested actuator and period)."""


class ReplayScene(ViewerScene):
    """The scene, able to jump: trails and the events list rebuilt for any frame."""

    def show(self, replay: Replay, index: int, previous: int | None) -> None:
        """Draw frame ``index`` of ``replay``; ``previous`` is the frame shown before."""
        frame = replay.frame(index)
        if previous is not None and index == previous + 1:
            self.update(frame)
            return
        self.clear_trails()
        self.events = replay.events_before(index)
        start = max(0, index - self.trail_points)
        for name, trail in self.trails.items():
            for j in range(start, index):
                position = replay.position(j, name)
                if position is not None and (not trail or np.any(trail[-1] != position)):
                    trail.append(position.copy())
        self.update(frame)
        self._draw_trails()
        self.timeline.content = self._timeline_text()

    def _draw_trails(self) -> None:
        for name, trail in self.trails.items():
            line = self.trail_lines[name]
            if len(trail) < 2:
                line.visible = False
                continue
            points = np.asarray(trail, dtype=np.float32)
            line.points = np.stack([points[:-1], points[1:]], axis=1)
            colour = np.asarray(self._colour_of(name), dtype=np.uint8)
            line.colors = np.broadcast_to(colour, (len(points) - 1, 2, 3)).copy()
            line.visible = True


def _outcome_text(replay: Replay) -> str:
    summary = replay.summary
    if summary is None:
        return "**Outcome**: none recorded"
    keys = ("success", "outcome", "final_error_m", "time_s", "transfers", "retries", "makespan")
    lines = ["**Outcome** (summary.json)", ""]
    lines += [f"- {k}: {_plain(summary[k])}" for k in keys if k in summary]
    if "modules_visited" in summary:
        lines.append("- modules: " + " → ".join(f"M{m}" for m in summary["modules_visited"]))
    for obj in summary.get("objects", []) if isinstance(summary.get("objects"), list) else []:
        if isinstance(obj, Mapping):
            lines.append(f"- {obj.get('name', '?')}: {obj.get('outcome', '?')}")
    return "\n".join(lines)


def _plain(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _header_text(replay: Replay) -> str:
    lines = [f"**Replay** `{replay.run_dir.name}`", "", f"status: **{replay.status}**"]
    lines += [f"- {note}" for note in replay.notes]
    return "\n".join(lines)


def _marks(events: list[Event], t0: float, t1: float) -> tuple[float | tuple[float, str], ...]:
    """Slider marks: a dot at each event (at most :data:`EVENT_MARKS`, none closer than
    :data:`MARK_SPACING` of the run to the previous), labels at the two ends only (a label
    per event would overlap on a slider a few centimetres wide)."""
    dots: list[float] = []
    spacing = MARK_SPACING * max(t1 - t0, 1e-9)
    for event in events:
        if not t0 < event.time_s < t1 or len(dots) >= EVENT_MARKS:
            continue
        if dots and event.time_s - dots[-1] < spacing:
            continue
        dots.append(round(event.time_s, 3))
    return ((round(t0, 3), f"{t0:.1f} s"), *dots, (round(t1, 3), f"{t1:.1f} s"))


def _shown_events(replay: Replay) -> list[Event]:
    return [e for e in replay.events if e.kind not in HIDDEN_KINDS and np.isfinite(e.time_s)]


class ReplayPage:
    """One replay on a viser server: the scene and the timeline controls."""

    def __init__(self, server: viser.ViserServer, replay: Replay, *, at_s: float = 0.0) -> None:
        self.server = server
        self.replay = replay
        self.scene = ReplayScene(server, replay.setup)
        self.index: int | None = None
        self.playing = False
        self._lock = threading.RLock()
        times = replay.times
        self.period_s = float(np.median(np.diff(times))) if times.size > 1 else 0.1
        gui = server.gui
        gui.add_markdown(_header_text(replay), order=0.0)
        events = _shown_events(replay)
        t0, t1 = float(times[0]), float(times[-1])
        marks = _marks(events, t0, t1)
        self.slider = gui.add_slider(
            "time (s)",
            min=round(t0, 3),
            max=round(max(t1, t0 + self.period_s), 3),
            step=round(self.period_s, 3),
            initial_value=round(min(max(at_s, t0), t1), 3),
            marks=marks,
            order=1.0,
        )
        self.play_button = gui.add_button("Play", order=2.0)
        self.steps = gui.add_button_group("step", ("◀ back", "forward ▶"), order=3.0)
        self.speed = gui.add_dropdown("speed", SPEEDS, initial_value="1x", order=4.0)
        labels = [f"{e.time_s:.1f} s {e.kind}: {e.message}"[:80] for e in events[:LISTED_EVENTS]]
        self._event_times = [e.time_s for e in events[:LISTED_EVENTS]]
        self.jump = gui.add_dropdown(
            "jump to event", ("–", *labels) if labels else ("–",), initial_value="–", order=5.0
        )
        gui.add_markdown(_outcome_text(replay), order=6.0)
        self._connect()
        self.show(replay.index_at(float(self.slider.value)))

    def _connect(self) -> None:
        self.slider.on_update(lambda _: self.show(self.replay.index_at(float(self.slider.value))))
        self.play_button.on_click(lambda _: self.set_playing(not self.playing))
        self.steps.on_click(lambda event: self.step(-1 if "back" in str(event.target.value) else 1))
        self.jump.on_update(lambda _: self._jump())

    # ------------------------------------------------------------------ actions
    def show(self, index: int) -> None:
        """Draw frame ``index`` (the slider is left where it is)."""
        with self._lock:
            index = min(max(index, 0), len(self.replay) - 1)
            if index == self.index:
                return
            self.scene.show(self.replay, index, self.index)
            self.index = index

    def seek(self, time_s: float) -> None:
        """Move the slider (and so the scene) to ``time_s``."""
        i = self.replay.index_at(time_s)
        self.slider.value = round(float(self.replay.times[i]), 3)  # type: ignore[misc]
        self.show(i)

    def step(self, by: int) -> None:
        self.set_playing(False)
        current = self.index if self.index is not None else 0
        i = min(max(current + by, 0), len(self.replay) - 1)
        self.seek(float(self.replay.times[i]))

    def set_playing(self, playing: bool) -> None:
        self.playing = playing
        self.play_button.label = "Pause" if playing else "Play"

    def _jump(self) -> None:
        labels = list(self.jump.options)
        k = labels.index(self.jump.value) - 1 if self.jump.value in labels else -1
        if 0 <= k < len(self._event_times):
            self.set_playing(False)
            self.seek(self._event_times[k])

    @property
    def speed_factor(self) -> float:
        return float(str(self.speed.value).rstrip("x"))

    def tick(self, wall_dt_s: float) -> None:
        """Advance a playing replay by ``wall_dt_s`` times the speed; stop at the end."""
        if not self.playing:
            return
        now = float(self.slider.value) + wall_dt_s * self.speed_factor
        end = float(self.replay.times[-1])
        if now >= end:
            now = end
            self.set_playing(False)
        with self._lock:
            self.slider.value = round(now, 3)  # type: ignore[misc]
            self.show(self.replay.index_at(now))

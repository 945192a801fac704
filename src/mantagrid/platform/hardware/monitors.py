"""Faults the hardware platform survives, turned into :class:`Event` s.

- :class:`LinkMonitor` watches every board's link counters (damaged, stray and late
  frames, retries, resets) and reports what grew since the last look: ``frame_error``
  (the driver absorbed it by retrying) and ``board_reset`` (an unexpected READY line: the
  board lost its homing and will refuse targets).
- :class:`TrackingMonitor` watches the mocap stream and the scene's rigid bodies and
  reports transitions only (once per dropout, not every period): ``mocap_stale`` /
  ``mocap_restored`` (no fresh frame at all) and ``rigid_body_lost`` /
  ``rigid_body_found`` (frames arrive but one body is not tracked in them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from mantagrid.drivers.bus import ActuatorBus
from mantagrid.events import Event
from mantagrid.platform.base import TrackedPose

FRAME_COUNTERS = (
    "checksum_errors",
    "malformed_replies",
    "sequence_errors",
    "timeouts",
    "retries",
    "damaged_requests",
)
"""Link counters that count damaged, truncated, stray or missing frames."""


class LinkMonitor:
    """Reports growth of the boards' link counters (see the module docstring)."""

    def __init__(self) -> None:
        self._seen: dict[str, dict[str, int]] = {}
        self.frame_errors = 0
        """Frame problems reported so far (sum of the counter increases)."""

    def baseline(self, bus: ActuatorBus) -> None:
        """Take the present counters as the reference (nothing to report)."""
        self._seen = {b: c.link.counters.as_dict() for b, c in bus.connections.items()}

    def events(self, bus: ActuatorBus, time_s: float) -> list[Event]:
        out: list[Event] = []
        for board_id, conn in bus.connections.items():
            now = conn.link.counters.as_dict()
            before = self._seen.get(board_id, {})
            self._seen[board_id] = now
            delta = {k: now[k] - before.get(k, 0) for k in FRAME_COUNTERS}
            grown = {k: v for k, v in delta.items() if v > 0}
            if grown:
                self.frame_errors += sum(grown.values())
                what = ", ".join(f"{k} +{v}" for k, v in grown.items())
                out.append(
                    Event(
                        time_s=time_s,
                        kind="frame_error",
                        message=f"board {board_id}: {what} (absorbed by the driver's retries)",
                        data={"board": board_id, **grown},
                    )
                )
            resets = now["resets"] - before.get("resets", now["resets"])
            if resets > 0:
                out.append(
                    Event(
                        time_s=time_s,
                        kind="board_reset",
                        message=f"board {board_id} reset unexpectedly (brown-out?); it has "
                        "lost its homing and will refuse targets",
                        data={"board": board_id, "resets": resets},
                    )
                )
        return out


class TrackingMonitor:
    """Reports changes of mocap freshness and of rigid-body tracking."""

    def __init__(self, rigid_bodies: Mapping[str, int | str]) -> None:
        self.rigid_bodies = dict(rigid_bodies)
        self._stale = False
        self._lost: set[str] = set()

    def reset(self) -> None:
        self._stale = False
        self._lost = set()

    def events(
        self,
        poses: Mapping[str, TrackedPose],
        names: Sequence[str],
        frame_age_s: float | None,
        staleness_limit_s: float,
        time_s: float,
    ) -> list[Event]:
        out: list[Event] = []
        stale = frame_age_s is None or frame_age_s > staleness_limit_s
        if stale and not self._stale:
            age = "no frame" if frame_age_s is None else f"last frame {frame_age_s:.3f} s ago"
            out.append(
                Event(
                    time_s=time_s,
                    kind="mocap_stale",
                    message=f"motion capture stale ({age}, limit {staleness_limit_s:g} s): "
                    "every pose is invalid",
                    data={"frame_age_s": frame_age_s},
                )
            )
        elif not stale and self._stale:
            out.append(
                Event(
                    time_s=time_s,
                    kind="mocap_restored",
                    message="motion capture frames arrive again",
                    data={"frame_age_s": frame_age_s},
                )
            )
        self._stale = stale
        if stale:
            return out
        for name in names:
            pose = poses[name]
            body = self.rigid_bodies.get(name)
            if not pose.valid and name not in self._lost:
                self._lost.add(name)
                out.append(
                    Event(
                        time_s=time_s,
                        kind="rigid_body_lost",
                        message=f"rigid body {body!r} of {name!r} is not tracked (occluded, "
                        "or off the platform); its pose is invalid",
                        data={"object": name, "rigid_body": body},
                    )
                )
            elif pose.valid and name in self._lost:
                self._lost.discard(name)
                out.append(
                    Event(
                        time_s=time_s,
                        kind="rigid_body_found",
                        message=f"rigid body {body!r} of {name!r} is tracked again",
                        data={"object": name, "rigid_body": body},
                    )
                )
        return out

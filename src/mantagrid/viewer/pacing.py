"""Pacing a simulation to a speed, and the real-time factor it achieves.

:class:`Pacer` is told the simulated time after each control period; it sleeps until the
wall clock has caught up with ``simulated / speed`` (``speed=None``: as fast as possible) and
measures the factor achieved over the last few periods. A run that falls behind by more than
:data:`MAX_LAG_S` is re-anchored rather than let sprint to catch up, so the page shows what
the backend can do. The clock and the sleep are injectable (tests use a fake clock).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

SPEEDS: dict[str, float | None] = {
    "×0.25": 0.25,
    "×0.5": 0.5,
    "×1": 1.0,
    "×2": 2.0,
    "×4": 4.0,
    "as fast as possible": None,
}
"""The page's speed choices: a factor over real time, or None for as fast as possible."""
MAX_LAG_S = 0.5
WINDOW = 20
"""Periods over which the achieved factor is measured."""
KEEPS_UP = 0.95
"""A run keeps up when it achieves at least this share of the asked speed."""


class Pacer:
    """Sleeps to hold a simulation at ``speed`` times real time; measures what it gets."""

    def __init__(
        self,
        speed: float | None = 1.0,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.speed = speed
        self.clock = clock
        self.sleep = sleep
        self._anchor: tuple[float, float] | None = None
        self._window: deque[tuple[float, float]] = deque(maxlen=WINDOW + 1)

    def set_speed(self, speed: float | None) -> None:
        self.speed = speed
        self.restart()

    def restart(self) -> None:
        """Forget the timing so far (after a pause, a reset, a change of speed)."""
        self._anchor = None
        self._window.clear()

    def tick(self, sim_time_s: float) -> None:
        """The simulation has reached ``sim_time_s``: wait as the speed asks, then measure."""
        now = self.clock()
        if self._anchor is None or sim_time_s < self._anchor[1]:
            self._anchor = (now, sim_time_s)
            self._window.clear()
        elif self.speed is not None:
            wall0, sim0 = self._anchor
            due = wall0 + (sim_time_s - sim0) / self.speed
            if due > now:
                self.sleep(due - now)
                now = self.clock()
            elif now - due > MAX_LAG_S:
                self._anchor = (now, sim_time_s)
        self._window.append((now, sim_time_s))

    @property
    def factor(self) -> float | None:
        """Simulated seconds per wall second over the last periods (None: too few yet)."""
        if len(self._window) < 2:
            return None
        (w0, s0), (w1, s1) = self._window[0], self._window[-1]
        if w1 <= w0:
            return None
        return (s1 - s0) / (w1 - w0)

    @property
    def keeps_up(self) -> bool | None:
        """Whether the achieved factor is the asked speed (None: unknown, or no speed)."""
        factor = self.factor
        if factor is None or self.speed is None:
            return None
        return factor >= KEEPS_UP * self.speed

    def describe(self) -> str:
        """The page's line: achieved factor, asked speed, whether it keeps up."""
        factor = self.factor
        achieved = "–" if factor is None else f"×{factor:.2f}"
        if self.speed is None:
            return f"real-time factor {achieved} (as fast as the backend allows)"
        verdict = {None: "measuring", True: "keeps up", False: "cannot keep up"}[self.keeps_up]
        return f"real-time factor {achieved} of ×{self.speed:g} asked: {verdict}"

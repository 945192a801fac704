"""Wall-clock pacing of the control loop, and what it achieved.

:class:`Pacer` keeps a schedule of period ends (ticks). :meth:`Pacer.wait` sleeps until the
end of the current period; when that end has already passed by more than the tolerance,
the period *overran*: the lateness is returned and the schedule restarts from now (it does
not try to catch up with short periods, which would shake the fabric). With ``pace=False``
it never sleeps (tests and benchmarks run as fast as the links answer).

:class:`LoopStats` records the achieved period (observation to observation) and the command
round trip (time spent talking to the boards in one period) and summarises them.
"""

from __future__ import annotations

import statistics
import time
from collections import deque
from collections.abc import Callable
from typing import Any

_KEEP = 100_000


class Pacer:
    """Ticks every ``period_s`` of wall-clock time (see the module docstring)."""

    def __init__(
        self,
        period_s: float,
        *,
        pace: bool = True,
        tolerance_s: float = 0.01,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.period_s = period_s
        self.pace = pace
        self.tolerance_s = tolerance_s
        self._clock = clock
        self._sleep = sleep
        self._tick = clock()
        self.overruns = 0

    @property
    def tick(self) -> float:
        """The end of the last period (clock time)."""
        return self._tick

    def restart(self) -> float:
        """Start the schedule now; returns the clock time used."""
        self._tick = self._clock()
        return self._tick

    def wait(self) -> float | None:
        """Sleep to the end of the current period; the lateness in seconds if it overran."""
        now = self._clock()
        if not self.pace:
            self._tick = now
            return None
        target = self._tick + self.period_s
        late = now - target
        if late > self.tolerance_s:
            self.overruns += 1
            self._tick = now
            return late
        if late < 0.0:
            self._sleep(-late)
        self._tick = target
        return None


def _summary(values: deque[float]) -> dict[str, float] | None:
    if not values:
        return None
    ordered = sorted(values)
    p95 = ordered[min(len(ordered) - 1, int(round(0.95 * (len(ordered) - 1))))]
    return {
        "median_ms": statistics.median(ordered) * 1e3,
        "p95_ms": p95 * 1e3,
        "max_ms": ordered[-1] * 1e3,
    }


class LoopStats:
    """Achieved periods and command round trips of a control loop."""

    def __init__(self) -> None:
        self.periods_s: deque[float] = deque(maxlen=_KEEP)
        self.round_trips_s: deque[float] = deque(maxlen=_KEEP)
        self.overruns = 0

    def clear(self) -> None:
        self.periods_s.clear()
        self.round_trips_s.clear()
        self.overruns = 0

    def record(self, period_s: float | None, round_trip_s: float) -> None:
        if period_s is not None:
            self.periods_s.append(period_s)
        self.round_trips_s.append(round_trip_s)

    @property
    def rate_hz(self) -> float | None:
        """Achieved control rate: 1 / mean period."""
        if not self.periods_s:
            return None
        return len(self.periods_s) / sum(self.periods_s)

    def summary(self) -> dict[str, Any]:
        """Rate, period and round-trip statistics (milliseconds), overruns."""
        return {
            "periods": len(self.periods_s),
            "rate_hz": self.rate_hz,
            "period": _summary(self.periods_s),
            "round_trip": _summary(self.round_trips_s),
            "overruns": self.overruns,
        }

"""The last phase of a reach program: position control until the object has settled at
its target, then, where the config asks, refining it towards a tighter aim
(``ReachConfig.refine``). A mixin of :class:`~mantagrid.runtime.reach_program.ReachProgram`,
which provides the members declared here."""

from __future__ import annotations

import math
from collections.abc import Generator

from mantagrid.control.arbiter import ActuatorRequest
from mantagrid.control.position import PositionController
from mantagrid.platform.base import Observation
from mantagrid.runtime.reach_config import ReachConfig, ReachTask


class SettlingPhases:
    """Settling and refining, on the program's position controller of the target module."""

    config: ReachConfig
    task: ReachTask
    name: str
    period_s: float
    target_module: int

    # provided by the program
    def _xy(self) -> tuple[float, float]:
        raise NotImplementedError

    def _speed(self) -> float:
        raise NotImplementedError

    def _velocity(self) -> tuple[float, float]:
        raise NotImplementedError

    def _module_now(self) -> int:
        raise NotImplementedError

    def _controller(self, module: int) -> PositionController:
        raise NotImplementedError

    def _event(self, kind: str, message: str, **data: object) -> None:
        raise NotImplementedError

    def _position(
        self, module: int, target: tuple[float, float], role: str
    ) -> Generator[ActuatorRequest, Observation, None]:
        raise NotImplementedError

    def active_time_s(self) -> float:
        raise NotImplementedError

    def _error_m(self, ahead_s: float = 0.0) -> float:
        """How far the object is from its target, or (``ahead_s``) will be at its velocity."""
        x, y = self._xy()
        if ahead_s > 0.0:
            vx, vy = self._velocity()
            x, y = x + vx * ahead_s, y + vy * ahead_s
        return math.hypot(x - self.task.target[0], y - self.task.target[1])

    def _settled_at_target(self, radius_m: float | None = None) -> bool:
        radius = self.config.success.threshold_m if radius_m is None else radius_m
        return self._error_m() < radius and self._speed() < self.config.success.settle_speed_mps

    def _final_positioning(self) -> Generator[ActuatorRequest, Observation, bool]:
        """Position control on the target module until settled (then, with
        ``config.refine.aim_m``, :meth:`_refine`); False if the object left the module."""
        self._event("phase", f"position control in M{self.target_module}", phase="position")
        self._controller(self.target_module).reset()
        if not (yield from self._position_until_settled()):
            return False
        if self.config.refine.aim_m is None:
            return True
        inside = yield from self._refine(self.config.refine.aim_m)
        if inside is None:
            return False
        return inside or (yield from self._position_until_settled())

    def _position_until_settled(
        self, radius_m: float | None = None
    ) -> Generator[ActuatorRequest, Observation, bool]:
        """Position control until the object has been within ``radius_m`` (default the
        success radius) and slow for ``settle_time_s``; False if it left the module."""
        settled_for = 0.0
        while settled_for < self.config.success.settle_time_s:
            if self._module_now() != self.target_module:
                return False
            yield from self._position(self.target_module, self.task.target, "position")
            settled_for = settled_for + self.period_s if self._settled_at_target(radius_m) else 0.0
        return True

    def _refine(self, aim_m: float) -> Generator[ActuatorRequest, Observation, bool | None]:
        """Go on positioning a settled object towards ``aim_m``: until it has settled within
        it, for at most ``refine.max_time_s``, never past the timeout, and no longer once it
        is (or at its velocity will be by the next step) ``refine.slack_m`` further from its
        target than it settled. True: it ended within the success radius; False: outside it
        (it must settle again); None: it left the module."""
        refine, success = self.config.refine, self.config.success
        settled_error = self._error_m()
        self._event(
            "phase",
            f"{self.name} settled {settled_error:.3f} m from its target; refining towards "
            f"{aim_m:g} m",
            phase="refine",
        )
        limit = min(settled_error + refine.slack_m, success.threshold_m)
        refined_for = aimed_for = 0.0
        while (
            refined_for < refine.max_time_s
            and self.active_time_s() + self.period_s <= self.config.timeout_s
        ):
            if self._module_now() != self.target_module:
                return None
            yield from self._position(self.target_module, self.task.target, "refine")
            refined_for += self.period_s
            aimed_for = aimed_for + self.period_s if self._settled_at_target(aim_m) else 0.0
            if aimed_for >= success.settle_time_s:
                return True
            if max(self._error_m(), self._error_m(self.period_s)) > limit:
                break
        return self._error_m() < success.threshold_m
